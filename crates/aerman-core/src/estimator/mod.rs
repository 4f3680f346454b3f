//! Disturbance estimator (Section III-B-1): Kalman filters for the
//! unmeasured `ω̇_b`, `v̇_b` and `q̈`, then `F̂_dis` and `τ̂_dis` by eq20 and
//! eq21 (or the exact form).
//!
//! Process model shipped: per-axis integrator chains `[x, ẋ, ẍ]` with white
//! jerk ([`crate::kalman`]), observed by the gyro (`ω_b`), motion capture
//! (`p_n`, `v_n`), the accelerometer (`v̇_n = R f_b + g e3`) and the joint
//! encoders (`q`, `q̇`). When the rotor speeds are known, the coupled rigid
//! body dynamics (eq12/eq13 with the exact arm momentum) are solved for
//! `(v̇_b, ω̇_b)` and fed to the filters as a pseudo-measurement of the
//! acceleration minus a random-walk bias: the chain alone must differentiate
//! the gyro and lags; the model does not, and the bias state keeps what the
//! model does not know (payload, a weak rotor) from biasing `ω̇` and `v̇`.
//! A known `q̈` (trajectory planner) replaces the joint filters' estimate.
//!
//! Over 400 lines with its tests: one update is one sequence of filter
//! steps, kept in one function so that its order can be read; the noise
//! model is in `noise.rs`, the rigid-body model in [`crate::dynamics`].

use crate::allocation::{Allocator, RotorVec, MAX_ROTORS};
use crate::arm::{AlphaTrig, ALPHA_TRIG_NONE};
use crate::disturbance::{BodyMotion, Disturbance, TauForm};
use crate::error::{ConfigError, ErrorKind, Input, InputError};
use crate::inertia::InertiaParams;
use crate::kalman::{ChainBank, KalmanFault};
use crate::model::Model;
use crate::rotation::EulerTrig;
pub use crate::validate::{validate_dt, INPUT_LIMIT};
use crate::{Real, Vec3, MAX_LINKS};
use nalgebra::SVector;

mod noise;

pub use crate::dynamics::model_accelerations;
use crate::dynamics::{accelerations, uav_gyro_b};
pub use noise::EstimatorNoise;

/// Joint-space vector (entries past `n_links` are ignored).
pub type JointVec = [Real; MAX_LINKS];

/// What a vehicle measures at one instant. `Default` is at rest at the
/// origin, level, the arm at zero, no optional input.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement {
    /// `p_n`, NED position of O, m.
    pub position_n: Vec3,
    /// `v_n`, NED velocity of O, m/s.
    pub velocity_n: Vec3,
    /// `Φ = (φ, θ, ψ)`, rad.
    pub euler: Vec3,
    /// `ω_b`, gyro, rad/s, Σ_B.
    pub omega_b: Vec3,
    /// Joint angles, rad.
    pub q: JointVec,
    /// Joint rates, rad/s.
    pub qd: JointVec,
    /// Known joint accelerations (planner), rad/s².
    pub qdd: Option<JointVec>,
    /// Accelerometer `f_b = Rᵀ(v̇_n − g e3)`, m/s², Σ_B.
    pub specific_force_b: Option<Vec3>,
    /// Rotor speeds acting over the last step, rad/s, rotor order; slots
    /// past the model's rotor count are ignored.
    pub rotor_speeds: Option<[Real; MAX_ROTORS]>,
}

/// The scalar filter updates a step skipped ([`crate::kalman::KalmanFault`]:
/// innovation variance not positive or not finite), one bit per
/// measurement; 0 when every update was applied. A skipped update leaves
/// its filter as the prediction made it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SkippedUpdates(pub u32);

impl SkippedUpdates {
    /// Every update applied.
    pub const NONE: u32 = 0;
    /// Gyro `ω_b`.
    pub const GYRO: u32 = 1;
    /// Motion-capture position.
    pub const POSITION: u32 = 1 << 1;
    /// Motion-capture velocity.
    pub const VELOCITY: u32 = 1 << 2;
    /// Accelerometer.
    pub const ACCEL: u32 = 1 << 3;
    /// Joint encoders.
    pub const ENCODER: u32 = 1 << 4;
    /// Joint rates.
    pub const JOINT_RATE: u32 = 1 << 5;
    /// Known joint accelerations.
    pub const JOINT_ACCEL: u32 = 1 << 6;
    /// Model-predicted `ω̇_b`.
    pub const MODEL_OMEGA_DOT: u32 = 1 << 7;
    /// Model-predicted `v̇_n`.
    pub const MODEL_V_DOT: u32 = 1 << 8;

    /// True when `bit` is set.
    pub fn has(&self, bit: u32) -> bool {
        self.0 & bit != 0
    }
    /// True when any update was skipped.
    pub fn any(&self) -> bool {
        self.0 != 0
    }
    /// Set `bit` when `r` is a fault.
    fn note(&mut self, bit: u32, r: Result<(), KalmanFault>) {
        if r.is_err() {
            self.0 |= bit;
        }
    }
}

/// One step's estimate and each term's contribution (`Default`: all zero).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// Filtered `ω_b`, rad/s.
    pub omega_b: Vec3,
    /// `ω̇_b` estimate, rad/s², Σ_B.
    pub omega_dot_b: Vec3,
    /// `v̇_n` estimate, m/s², NED.
    pub v_dot_n: Vec3,
    /// Filtered joint angles, rad.
    pub q: JointVec,
    /// Filtered joint rates, rad/s.
    pub qd: JointVec,
    /// The joint accelerations used (the planner's or the filters'), rad/s².
    pub qdd: JointVec,
    /// Model-predicted `ω̇_b` (rad/s², Σ_B) when rotor speeds were given.
    pub model_omega_dot_b: Option<Vec3>,
    /// Model-predicted `v̇_n` (m/s², NED) when rotor speeds were given.
    pub model_v_dot_n: Option<Vec3>,
    /// Estimated angular acceleration the model does not explain (the bias
    /// state, true − model), rad/s², Σ_B.
    pub unmodelled_omega_dot_b: Vec3,
    /// Estimated linear acceleration the model does not explain, m/s², NED.
    pub unmodelled_v_dot_n: Vec3,
    /// Variable inertia parameters at the estimate (includes `r̈_oc`).
    pub inertia: InertiaParams,
    /// `F̂_dis` (NED), `τ̂_dis` (Σ_B) and their terms.
    pub disturbance: Disturbance,
    /// The filter updates skipped this step.
    pub skipped: SkippedUpdates,
}

/// Kalman filters plus eq20/eq21: measurements in, `F̂_dis`, `τ̂_dis` out.
#[derive(Debug, Clone, Copy)]
pub struct DisturbanceEstimator {
    model: Model,
    allocator: Allocator,
    form: TauForm,
    noise: EstimatorNoise,
    dt: Real,
    /// Body-rate chains `[ω, ω̇, ω̈, b_ω]`, one per axis.
    rate: ChainBank<4, 3>,
    /// NED chains `[p, v, v̇, b_v]`.
    pos: ChainBank<4, 3>,
    /// Joint chains `[q, q̇, q̈]`.
    joint: ChainBank<3, MAX_LINKS>,
    /// The links' `sin α`, `cos α` (the arm's kinematics, `crate::arm`).
    alpha_sc: AlphaTrig,
    initialised: bool,
    /// The estimate, written in place by each update (no copy of it).
    estimate: Estimate,
}

/// The first `n` entries of a joint vector.
pub(crate) fn joints(v: &JointVec, n: usize) -> &[Real] {
    v.get(..n).unwrap_or(&[])
}

impl DisturbanceEstimator {
    /// Build for a model, loop step `dt` (s) and noise model.
    pub fn new(
        model: &Model,
        dt: Real,
        form: TauForm,
        noise: EstimatorNoise,
    ) -> Result<Self, ConfigError> {
        validate_dt(dt)?;
        noise.validate()?;
        let big = 1e2;
        let rate = ChainBank::with_bias(
            dt,
            noise.jerk_angular,
            noise.bias_angular,
            [big, big, big, 1.0],
        );
        let pos = ChainBank::with_bias(
            dt,
            noise.jerk_linear,
            noise.bias_linear,
            [big, big, big, 1.0],
        );
        let joint = ChainBank::new(dt, noise.jerk_joint, [big, big, big]);
        Ok(Self {
            model: *model,
            allocator: Allocator::new(model.rotors()),
            form,
            noise,
            dt,
            rate,
            pos,
            joint,
            alpha_sc: ALPHA_TRIG_NONE,
            initialised: false,
            estimate: Estimate::default(),
        })
    }

    /// Forget the filters' state; the next update starts afresh.
    pub fn reset(&mut self) {
        self.initialised = false;
    }

    /// The model, to change in place from the next update on, the filters
    /// keeping their state: the same platform with other link inertias (a
    /// payload folded in, `Controller::set_payload`; the caller keeps the
    /// rotors and the joints).
    pub(crate) fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }

    /// The platform.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// Rotor i produces nothing where bit i of `healthy` is clear: the
    /// model's wrench of the measured speeds leaves it out.
    pub fn set_rotor_health(&mut self, healthy: u32) {
        self.allocator = self.allocator.with_health(healthy);
    }
    /// The loop step, s.
    pub fn dt(&self) -> Real {
        self.dt
    }
    /// The `τ̂_dis` form.
    pub fn form(&self) -> TauForm {
        self.form
    }
    /// The noise model.
    pub fn noise(&self) -> &EstimatorNoise {
        &self.noise
    }

    /// One filter step. A refused measurement leaves the filters as they were.
    pub fn update(&mut self, m: &Measurement) -> Result<Estimate, InputError> {
        m.check(self.model.n_links())?;
        self.update_checked(m, m.rotor_speeds.as_ref(), &EulerTrig::new(&m.euler), None)?;
        Ok(self.estimate)
    }

    /// The estimate of the last [`DisturbanceEstimator::update_checked`]
    /// that succeeded (one that failed may have overwritten part of it).
    pub(crate) fn estimate(&self) -> &Estimate {
        &self.estimate
    }

    /// [`DisturbanceEstimator::update`] for a measurement already checked
    /// with [`Measurement::check`], reusing the caller's `sin`/`cos` of its
    /// Euler angles; `speeds` replaces `m.rotor_speeds` (the controller's
    /// own command when the measurement has none, without a copy of `m`);
    /// `gyro_b`, when given, is `ω × I_b ω` at `m.omega_b` (the law's, not
    /// computed twice). The estimate is written in place
    /// ([`DisturbanceEstimator::estimate`]).
    pub(crate) fn update_checked(
        &mut self,
        m: &Measurement,
        speeds: Option<&[Real; MAX_ROTORS]>,
        trig: &EulerTrig,
        gyro_b: Option<&Vec3>,
    ) -> Result<(), InputError> {
        let n = self.model.n_links();
        let rot = trig.rotation();
        let nz = self.noise;
        if !self.initialised {
            let w = &m.omega_b;
            let (p, v) = (&m.position_n, &m.velocity_n);
            self.rate.reset(
                [0, 1, 2].map(|i| {
                    SVector::<Real, 4>::new(w.get(i).copied().unwrap_or(0.0), 0.0, 0.0, 0.0)
                }),
            );
            self.pos.reset([0, 1, 2].map(|i| {
                let (pi, vi) = (p.get(i).copied(), v.get(i).copied());
                SVector::<Real, 4>::new(pi.unwrap_or(0.0), vi.unwrap_or(0.0), 0.0, 0.0)
            }));
            let mut x0 = [SVector::<Real, 3>::zeros(); MAX_LINKS];
            for ((x, q), qd) in x0.iter_mut().zip(m.q.iter()).zip(m.qd.iter()) {
                *x = SVector::<Real, 3>::new(*q, *qd, 0.0);
            }
            self.joint.reset(x0);
            self.initialised = true;
        }
        self.rate.predict();
        self.pos.predict();
        // Axes past the arm's links are never read.
        self.joint.predict_axes(n);
        let mut skipped = SkippedUpdates::default();
        let (rg, ra) = (nz.gyro * nz.gyro, nz.accel * nz.accel);
        let r = self.rate.update(0, m.omega_b.as_slice(), rg);
        skipped.note(SkippedUpdates::GYRO, r);
        let (rp, rv) = (nz.position * nz.position, nz.velocity * nz.velocity);
        let r = self.pos.update(0, m.position_n.as_slice(), rp);
        skipped.note(SkippedUpdates::POSITION, r);
        let r = self.pos.update(1, m.velocity_n.as_slice(), rv);
        skipped.note(SkippedUpdates::VELOCITY, r);
        if let Some(f) = &m.specific_force_b {
            let accel_n = rot * f + Vec3::new(0.0, 0.0, self.model.gravity());
            let r = self.pos.update(2, accel_n.as_slice(), ra);
            skipped.note(SkippedUpdates::ACCEL, r);
        }
        let (re, rr) = (nz.encoder * nz.encoder, nz.joint_rate * nz.joint_rate);
        let r = self.joint.update(0, joints(&m.q, n), re);
        skipped.note(SkippedUpdates::ENCODER, r);
        let r = self.joint.update(1, joints(&m.qd, n), rr);
        skipped.note(SkippedUpdates::JOINT_RATE, r);
        if let Some(a) = &m.qdd {
            // The planner's value is exact: pin the chains to it.
            let r = self.joint.update(2, joints(a, n), 1e-12);
            skipped.note(SkippedUpdates::JOINT_ACCEL, r);
        }
        // Entries past `n` are never written: they stay zero.
        let est = &mut self.estimate;
        let (q, qd, qdd) = (&mut est.q, &mut est.qd, &mut est.qdd);
        for (j, x) in self.joint.x.iter().enumerate().take(n) {
            let known = m.qdd.as_ref().and_then(|a| a.get(j).copied());
            if let (Some(a), Some(b), Some(c)) = (q.get_mut(j), qd.get_mut(j), qdd.get_mut(j)) {
                *a = x.x;
                *b = x.y;
                *c = known.unwrap_or(x.z);
            }
        }
        est.inertia = InertiaParams::from_joints(
            &self.model,
            joints(q, n),
            joints(qd, n),
            Some(joints(qdd, n)),
            &mut self.alpha_sc,
        )?;
        let ip = &self.estimate.inertia;
        // The model is evaluated at the measured rate, not the filtered one:
        // a filtered rate inside the model would close a loop through the
        // quadratic ω terms that bad data can drive to overflow.
        let mut model_acc = None;
        if let Some(speeds) = speeds {
            let wr = self.allocator.wrench(&RotorVec::from(*speeds));
            let gyro = match gyro_b {
                Some(g) => *g,
                None => uav_gyro_b(&self.model, &m.omega_b),
            };
            let (w, ts) = (&m.omega_b, &wr.torque_b);
            model_acc = accelerations(&self.model, ip, &rot, w, &gyro, wr.thrust, ts);
        }
        if let Some((vd, wd)) = &model_acc {
            let (rw, rv) = (
                nz.model_omega_dot * nz.model_omega_dot,
                nz.model_v_dot * nz.model_v_dot,
            );
            // z_model = acceleration − bias
            let h_rate = SVector::<Real, 4>::new(0.0, 1.0, 0.0, -1.0);
            let h_pos = SVector::<Real, 4>::new(0.0, 0.0, 1.0, -1.0);
            let r = self.rate.update_row(&h_rate, wd.as_slice(), rw);
            skipped.note(SkippedUpdates::MODEL_OMEGA_DOT, r);
            let r = self.pos.update_row(&h_pos, vd.as_slice(), rv);
            skipped.note(SkippedUpdates::MODEL_V_DOT, r);
        }
        // The gyro chain is [ω, ω̇, ω̈]; the position chain [p, v, v̇].
        let [r0, r1, r2] = &self.rate.x;
        let [p0, p1, p2] = &self.pos.x;
        let omega_b = Vec3::new(r0.x, r1.x, r2.x);
        let omega_dot_b = Vec3::new(r0.y, r1.y, r2.y);
        let v_dot_n = Vec3::new(p0.z, p1.z, p2.z);
        let motion = BodyMotion {
            rot_nb: rot,
            omega_b,
            omega_dot_b,
            v_dot_n,
        };
        let est = &mut self.estimate;
        est.disturbance = Disturbance::compute(&self.model, &est.inertia, &motion, self.form);
        let disturbance = &est.disturbance;
        let finite = crate::math::all_finite(
            [
                &disturbance.f_dis_n,
                &disturbance.tau_dis_b,
                &v_dot_n,
                &omega_dot_b,
            ]
            .into_iter()
            .flat_map(|v| v.iter()),
        );
        if !finite {
            self.initialised = false;
            return Err(InputError::new(Input::State, ErrorKind::NonFinite));
        }
        est.omega_b = omega_b;
        est.omega_dot_b = omega_dot_b;
        est.v_dot_n = v_dot_n;
        est.model_omega_dot_b = model_acc.map(|(_, wd)| wd);
        est.model_v_dot_n = model_acc.map(|(vd, _)| vd);
        est.unmodelled_omega_dot_b = Vec3::new(r0.w, r1.w, r2.w);
        est.unmodelled_v_dot_n = Vec3::new(p0.w, p1.w, p2.w);
        est.skipped = skipped;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ConfigOption;
    use crate::fixtures::paper_model as paper;
    use nalgebra::SMatrix;

    #[test]
    fn refuses_bad_measurements_and_parameters() {
        let m = paper();
        assert_eq!(
            DisturbanceEstimator::new(&m, 0.0, TauForm::Exact, EstimatorNoise::default()).err(),
            Some(ConfigError::new(ConfigOption::Dt, ErrorKind::BadRange))
        );
        let noise = EstimatorNoise {
            gyro: -1.0,
            ..EstimatorNoise::default()
        };
        assert_eq!(
            DisturbanceEstimator::new(&m, 1e-3, TauForm::Exact, noise).err(),
            Some(ConfigError::new(
                ConfigOption::NoiseGyro,
                ErrorKind::NotPositive
            ))
        );
        let mut est =
            DisturbanceEstimator::new(&m, 1e-3, TauForm::Exact, EstimatorNoise::default()).unwrap();
        let mut meas = Measurement::default();
        assert!(est.update(&meas).is_ok());
        meas.omega_b.y = Real::NAN;
        assert_eq!(
            est.update(&meas).err(),
            Some(InputError::new(Input::BodyRate, ErrorKind::NonFinite))
        );
        meas.omega_b.y = 0.0;
        meas.q[1] = 1e30;
        assert_eq!(
            est.update(&meas).err(),
            Some(InputError::new(Input::Q, ErrorKind::BadRange))
        );
    }

    /// A filter whose covariance went bad skips its updates, and the
    /// estimate says which (the other filters are unaffected).
    #[test]
    fn skipped_updates_are_reported() {
        let m = paper();
        let mut est =
            DisturbanceEstimator::new(&m, 1e-3, TauForm::Exact, EstimatorNoise::default()).unwrap();
        let meas = Measurement {
            specific_force_b: Some(Vec3::new(0.0, 0.0, -9.81)),
            rotor_speeds: Some([600.0; MAX_ROTORS]),
            ..Measurement::default()
        };
        assert_eq!(
            est.update(&meas).unwrap().skipped,
            SkippedUpdates::default()
        );
        est.pos
            .set_covariance(SMatrix::<Real, 4, 4>::identity() * -1e6);
        let skipped = est.update(&meas).unwrap().skipped;
        let pos = SkippedUpdates::POSITION
            | SkippedUpdates::VELOCITY
            | SkippedUpdates::ACCEL
            | SkippedUpdates::MODEL_V_DOT;
        assert_eq!(skipped, SkippedUpdates(pos));
        assert!(!skipped.has(SkippedUpdates::GYRO));
    }

    /// Once the filters' covariances are frozen at their fixed points, the
    /// estimates are those of filters never frozen, exactly, also when a
    /// sensor drops out for a step or the model pseudo-measurement stops.
    #[test]
    fn frozen_filters_give_the_unfrozen_estimates() {
        let m = paper();
        let nz = EstimatorNoise::default();
        let mut a = DisturbanceEstimator::new(&m, 1e-3, TauForm::Exact, nz).unwrap();
        let mut b = a;
        let meas = |k: usize| {
            let t = k as Real * 1e-3;
            let (s, c) = crate::math::sin_cos(6.0 * t);
            let mut q = [0.0; MAX_LINKS];
            q[0] = 0.2 * s;
            q[1] = -1.0 + 0.1 * c;
            Measurement {
                position_n: Vec3::new(0.01 * s, -0.02 * c, -1.0),
                velocity_n: Vec3::new(0.06 * c, 0.12 * s, 0.0),
                euler: Vec3::new(0.02 * s, -0.01 * c, 0.1),
                omega_b: Vec3::new(0.12 * c, 0.06 * s, 0.0),
                q,
                qd: [1.2 * c, -0.6 * s, 0.0, 0.0, 0.0, 0.0, 0.0],
                qdd: None,
                specific_force_b: (k != 2500).then_some(Vec3::new(0.1 * s, 0.0, -9.81)),
                rotor_speeds: (k != 2600).then_some([620.0; MAX_ROTORS]),
            }
        };
        let frozen = |e: &DisturbanceEstimator| {
            e.rate.is_frozen() && e.pos.is_frozen() && e.joint.is_frozen()
        };
        for k in 0..4500 {
            b.rate.set_covariance(b.rate.covariance());
            b.pos.set_covariance(b.pos.covariance());
            b.joint.set_covariance(b.joint.covariance());
            let (ea, eb) = (a.update(&meas(k)).unwrap(), b.update(&meas(k)).unwrap());
            assert_eq!(ea, eb, "step {k}");
            // Measured: all frozen 1650 steps after the start or a change.
            if k == 2400 {
                assert!(frozen(&a));
            }
            if k == 2601 {
                assert!(!a.pos.is_frozen() && !a.rate.is_frozen());
            }
        }
        assert!(frozen(&a) && !b.pos.is_frozen());
    }
}

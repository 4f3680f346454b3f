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

use crate::allocation::{Allocator, RotorVec};
use crate::arm::ArmKinematics;
use crate::disturbance::{BodyMotion, Disturbance, MotionTerms, TauForm};
use crate::error::{ConfigError, ConfigOption, ErrorKind, Input, InputError};
use crate::inertia::InertiaParams;
use crate::kalman::{ChainBank, KalmanFault};
use crate::model::Model;
use crate::rotation::{skew, EulerTrig};
pub use crate::validate::{validate_dt, INPUT_LIMIT};
use crate::{Mat3, Real, Vec3, MAX_LINKS};
use nalgebra::{SMatrix, SVector, Vector3};

/// Joint-space vector (entries past `n_links` are ignored).
pub type JointVec = [Real; MAX_LINKS];

/// Noise model: measurement standard deviations per sample and the
/// process-noise (jerk) power spectral densities.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorNoise {
    /// Gyro, rad/s.
    pub gyro: Real,
    /// Accelerometer specific force, m/s².
    pub accel: Real,
    /// Motion-capture position, m.
    pub position: Real,
    /// Motion-capture velocity, m/s.
    pub velocity: Real,
    /// Joint encoder angle, rad.
    pub encoder: Real,
    /// Joint rate, rad/s.
    pub joint_rate: Real,
    /// Model-predicted `ω̇_b` (pseudo-measurement), rad/s².
    pub model_omega_dot: Real,
    /// Model-predicted `v̇_n` (pseudo-measurement), m/s².
    pub model_v_dot: Real,
    /// Angular jerk PSD, rad²/s⁵.
    pub jerk_angular: Real,
    /// Linear jerk PSD, m²/s⁵.
    pub jerk_linear: Real,
    /// Joint jerk PSD, rad²/s⁵.
    pub jerk_joint: Real,
    /// PSD of the rate of the unmodelled angular acceleration, rad²/s⁵.
    pub bias_angular: Real,
    /// PSD of the rate of the unmodelled linear acceleration, m²/s⁵.
    pub bias_linear: Real,
}

impl Default for EstimatorNoise {
    /// The sensors of a real vehicle: gyro 0.003 rad/s,
    /// accelerometer 0.02 m/s², encoders 5e-4 rad, joint rates 0.01 rad/s,
    /// motion capture 1 mm and 0.01 m/s.
    fn default() -> Self {
        Self {
            gyro: 3e-3,
            accel: 2e-2,
            position: 1e-3,
            velocity: 1e-2,
            encoder: 5e-4,
            joint_rate: 1e-2,
            model_omega_dot: 0.2,
            model_v_dot: 0.2,
            jerk_angular: 1e3,
            jerk_linear: 1e3,
            jerk_joint: 1e3,
            bias_angular: 1e-2,
            bias_linear: 1e-2,
        }
    }
}

impl EstimatorNoise {
    /// Every field finite and strictly positive; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let all = [
            (ConfigOption::NoiseGyro, self.gyro),
            (ConfigOption::NoiseAccel, self.accel),
            (ConfigOption::NoisePosition, self.position),
            (ConfigOption::NoiseVelocity, self.velocity),
            (ConfigOption::NoiseEncoder, self.encoder),
            (ConfigOption::NoiseJointRate, self.joint_rate),
            (ConfigOption::NoiseModelOmegaDot, self.model_omega_dot),
            (ConfigOption::NoiseModelVDot, self.model_v_dot),
            (ConfigOption::NoiseJerkAngular, self.jerk_angular),
            (ConfigOption::NoiseJerkLinear, self.jerk_linear),
            (ConfigOption::NoiseJerkJoint, self.jerk_joint),
            (ConfigOption::NoiseBiasAngular, self.bias_angular),
            (ConfigOption::NoiseBiasLinear, self.bias_linear),
        ];
        for (option, v) in all {
            if !v.is_finite() {
                return Err(ConfigError::new(option, ErrorKind::NonFinite));
            }
            if v <= 0.0 {
                return Err(ConfigError::new(option, ErrorKind::NotPositive));
            }
        }
        Ok(())
    }
}

/// What a vehicle measures at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    /// Rotor speeds acting over the last step, rad/s, eq22 order.
    pub rotor_speeds: Option<[Real; 6]>,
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

/// One step's estimate and each term's contribution.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    kin: ArmKinematics,
    initialised: bool,
}

/// The whole system's spatial inertia about O in Σ_B, acting on `(a_b, ω̇_b)`.
pub(crate) fn spatial_inertia(model: &Model, ip: &InertiaParams) -> SMatrix<Real, 6, 6> {
    let ms = model.mass_total();
    let sr = skew(&ip.r_oc_b) * ms;
    let mut m = SMatrix::<Real, 6, 6>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Mat3::identity() * ms));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-sr));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&sr);
    m.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(model.uav().inertia_b + ip.i_man_b));
    m
}

/// eq12/eq13 with the exact arm momentum solved for `(v̇_n, ω̇_b)` given the
/// rotor wrench: `M [a_b; ω̇_b] = rhs` with `M` the spatial inertia about O.
pub fn model_accelerations(
    model: &Model,
    ip: &InertiaParams,
    rot_nb: &Mat3,
    omega_b: &Vec3,
    thrust: Real,
    torque_b: &Vec3,
) -> Option<(Vec3, Vec3)> {
    let ms = model.mass_total();
    let w = omega_b;
    let r = &ip.r_oc_b;
    let t = MotionTerms::new(ip, w);
    let g_b = rot_nb.transpose() * Vec3::new(0.0, 0.0, model.gravity());
    let ib = model.uav().inertia_b;
    let rhs1 = Vec3::new(0.0, 0.0, -thrust) + g_b * ms
        - (t.centripetal_b + t.coriolis_b + ip.r_oc_ddot_b) * ms;
    let rhs2 = torque_b - w.cross(&(ib * w)) - t.gyro_b - t.inertia_rate_b + r.cross(&g_b) * ms
        - t.momentum_transport_b
        - ip.l_man_dot_b;
    let mut rhs = SVector::<Real, 6>::zeros();
    rhs.fixed_rows_mut::<3>(0).copy_from(&rhs1);
    rhs.fixed_rows_mut::<3>(3).copy_from(&rhs2);
    let sol = spatial_inertia(model, ip).cholesky()?.solve(&rhs);
    let a_b: Vector3<Real> = sol.fixed_rows::<3>(0).into_owned();
    let wd_b: Vector3<Real> = sol.fixed_rows::<3>(3).into_owned();
    Some((rot_nb * a_b, wd_b))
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
            kin: ArmKinematics::default(),
            initialised: false,
        })
    }

    /// Forget the filters' state; the next update starts afresh.
    pub fn reset(&mut self) {
        self.initialised = false;
    }

    /// The platform.
    pub fn model(&self) -> &Model {
        &self.model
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
        self.update_checked(m, &EulerTrig::new(&m.euler))
    }

    /// [`DisturbanceEstimator::update`] for a measurement already checked
    /// with [`Measurement::check`], reusing the caller's `sin`/`cos` of its
    /// Euler angles.
    pub(crate) fn update_checked(
        &mut self,
        m: &Measurement,
        trig: &EulerTrig,
    ) -> Result<Estimate, InputError> {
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
        self.joint.predict();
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
        let mut q = [0.0; MAX_LINKS];
        let mut qd = [0.0; MAX_LINKS];
        let mut qdd = [0.0; MAX_LINKS];
        for (j, x) in self.joint.x.iter().enumerate().take(n) {
            let known = m.qdd.as_ref().and_then(|a| a.get(j).copied());
            if let (Some(a), Some(b), Some(c)) = (q.get_mut(j), qd.get_mut(j), qdd.get_mut(j)) {
                *a = x.x;
                *b = x.y;
                *c = known.unwrap_or(x.z);
            }
        }
        self.kin.update(
            &self.model,
            joints(&q, n),
            joints(&qd, n),
            Some(joints(&qdd, n)),
        )?;
        let ip = InertiaParams::from_kinematics(&self.model, &self.kin);
        // The model is evaluated at the measured rate, not the filtered one:
        // a filtered rate inside the model would close a loop through the
        // quadratic ω terms that bad data can drive to overflow.
        let mut model_acc = None;
        if let Some(speeds) = &m.rotor_speeds {
            let wr = self.allocator.wrench(&RotorVec::from(*speeds));
            model_acc =
                model_accelerations(&self.model, &ip, &rot, &m.omega_b, wr.thrust, &wr.torque_b);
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
        let disturbance = Disturbance::compute(&self.model, &ip, &motion, self.form);
        let finite = crate::validate::all_finite(disturbance.f_dis_n.as_slice())
            && crate::validate::all_finite(disturbance.tau_dis_b.as_slice())
            && crate::validate::all_finite(v_dot_n.as_slice())
            && crate::validate::all_finite(omega_dot_b.as_slice());
        if !finite {
            self.initialised = false;
            return Err(InputError::new(Input::State, ErrorKind::NonFinite));
        }
        Ok(Estimate {
            omega_b,
            omega_dot_b,
            v_dot_n,
            q,
            qd,
            qdd,
            model_omega_dot_b: model_acc.map(|(_, wd)| wd),
            model_v_dot_n: model_acc.map(|(vd, _)| vd),
            unmodelled_omega_dot_b: Vec3::new(r0.w, r1.w, r2.w),
            unmodelled_v_dot_n: Vec3::new(p0.w, p1.w, p2.w),
            inertia: ip,
            disturbance,
            skipped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_model as paper;

    /// The model accelerations satisfy eq19 with the exact disturbance.
    #[test]
    fn model_accelerations_satisfy_eq19() {
        let m = paper();
        let mut k = ArmKinematics::default();
        k.update(&m, &[0.4, -0.8], &[1.2, -0.7], Some(&[3.0, -5.0]))
            .unwrap();
        let ip = InertiaParams::from_kinematics(&m, &k);
        let rot = EulerTrig::new(&Vec3::new(0.1, -0.2, 0.7)).rotation();
        let w = Vec3::new(0.3, -0.5, 0.2);
        let (thrust, tau) = (52.0, Vec3::new(0.4, -0.3, 0.05));
        let (vd, wd) = model_accelerations(&m, &ip, &rot, &w, thrust, &tau).unwrap();
        let d = Disturbance::compute(
            &m,
            &ip,
            &BodyMotion {
                rot_nb: rot,
                omega_b: w,
                omega_dot_b: wd,
                v_dot_n: vd,
            },
            TauForm::Exact,
        );
        let ib = m.uav().inertia_b;
        let res_rot = ib * wd + w.cross(&(ib * w)) - tau - d.tau_dis_b;
        let ms = m.mass_total();
        let res_lin = vd * ms + rot * Vec3::new(0.0, 0.0, thrust)
            - Vec3::new(0.0, 0.0, ms * m.gravity())
            - d.f_dis_n;
        assert!(res_rot.norm() < 1e-12, "{res_rot}");
        assert!(res_lin.norm() < 1e-12, "{res_lin}");
    }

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
        let mut meas = Measurement {
            position_n: Vec3::zeros(),
            velocity_n: Vec3::zeros(),
            euler: Vec3::zeros(),
            omega_b: Vec3::zeros(),
            q: [0.0; MAX_LINKS],
            qd: [0.0; MAX_LINKS],
            qdd: None,
            specific_force_b: None,
            rotor_speeds: None,
        };
        assert!(est.update(&meas).is_ok());
        meas.omega_b.y = Real::NAN;
        assert_eq!(
            est.update(&meas).err(),
            Some(InputError::new(Input::BodyRate, ErrorKind::NonFinite))
        );
        meas.omega_b.y = 0.0;
        meas.q[1] = 1e300;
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
            position_n: Vec3::zeros(),
            velocity_n: Vec3::zeros(),
            euler: Vec3::zeros(),
            omega_b: Vec3::zeros(),
            q: [0.0; MAX_LINKS],
            qd: [0.0; MAX_LINKS],
            qdd: None,
            specific_force_b: Some(Vec3::new(0.0, 0.0, -9.81)),
            rotor_speeds: Some([600.0; 6]),
        };
        assert_eq!(
            est.update(&meas).unwrap().skipped,
            SkippedUpdates::default()
        );
        est.pos.p = SMatrix::<Real, 4, 4>::identity() * -1e6;
        let skipped = est.update(&meas).unwrap().skipped;
        let pos = SkippedUpdates::POSITION
            | SkippedUpdates::VELOCITY
            | SkippedUpdates::ACCEL
            | SkippedUpdates::MODEL_V_DOT;
        assert_eq!(skipped, SkippedUpdates(pos));
        assert!(!skipped.has(SkippedUpdates::GYRO));
    }
}

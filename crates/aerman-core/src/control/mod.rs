//! The hierarchical controller (Section III-B-2/3), composed of
//! - [`position`]: the outer loop `ν1 = K₁ x + p̈_d` (eq32) and the force
//!   demand of eq24 with its thrust floor and tilt limit;
//! - [`reference`](mod@reference): the desired attitude `Φ_d` that eq24
//!   gives (derived as in `docs/derivations.md#eq27`, not eq27 as printed),
//!   its rate fed forward analytically and its acceleration;
//! - [`attitude`]: `ν2 = K₂ x + Φ̈_d` and the feedback-linearising torque
//!   of eq28 with `−τ̂_dis`;
//! - eq22 allocation ([`crate::allocation`]);
//! - [`integral`]: integral action on `x, y, z, ψ` with anti-windup (beyond
//!   the paper; on by default, `integral_gain = 0` gives eq32 as printed),
//!   and on roll and pitch (`tilt_integral`, by default with lagged rotors);
//! - the rotor model [`crate::rotor`]: the speeds delivered are predicted
//!   from the commands and fed to the estimator when none are measured;
//!   with `rotor_lead_tau` the command leads the lag
//!   (`docs/derivations.md#lead`).
//! - `payload.rs`: a payload folded into the model, set by the caller or
//!   identified inside the step (`docs/derivations.md#payload`).
//!
//! This module is over 400 lines because it holds what a caller of the
//! controller sees, each type documented field by field (the set point,
//! the status bits, the output), and the composition; the options and
//! their one validation are in `config.rs`, the arithmetic of the loops in
//! the submodules.
//!
//! State `x = (e_p, e_v, e_Φ, e_Φ̇)` (eq30, `docs/derivations.md#eq30`),
//! `e = actual − desired`, NED and Euler rates. The rows of `K` for `ν1` are
//! evaluated with the previous step's `Φ_d` (the attitude reference they
//! help define), the rows for `ν2` with the current one.

pub mod attitude;
mod config;
pub mod integral;
mod payload;
pub mod position;
pub mod reference;
mod rotors;

pub use attitude::wrap_pi;
pub use config::{ControllerConfig, DEFAULT_ROTOR_LEAD_TAU, DEFAULT_UNMODELLED_TORQUE_FRACTION};
pub use reference::thrust_attitude;

use crate::allocation::{lost, Allocator, Saturation, Wrench, MAX_ROTORS};
use crate::dynamics::spatial_inertia;
use crate::error::{ConfigError, ConfigOption, ErrorKind, InputError};
use crate::estimator::{DisturbanceEstimator, Estimate, Measurement};
use crate::model::{LinkParams, Model};
use crate::payload::{PayloadFilter, Theta};
use crate::rotation::EulerTrig;
use crate::{Mat3, Real, Vec3};
use attitude::attitude_error;
use integral::{Integral, StepLimits};
use nalgebra::{SMatrix, SVector};
use position::PositionLoop;
use reference::{AttitudeReference, ReferenceInput};
use rotors::RotorCommands;

/// State feedback gain of eq32: `u = K x`, rows `(ν1, ν2)`, columns
/// `(e_p, e_v, e_Φ, e_Φ̇)`.
pub type GainMatrix = SMatrix<Real, 6, 12>;

/// Status bits of one control step (0 = nominal).
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ControlStatus(pub u32);

impl ControlStatus {
    /// Nominal: nothing to report.
    pub const OK: u32 = 0;
    /// Allocation could not deliver the demanded wrench.
    pub const SATURATED: u32 = 1;
    /// The vertical thrust demand was raised to its floor.
    pub const THRUST_FLOOR: u32 = 1 << 1;
    /// The desired tilt was limited to `max_tilt`.
    pub const TILT_LIMITED: u32 = 1 << 2;
    /// The `asin` argument of `φ_d` was clamped to [−1, 1].
    pub const ASIN_CLAMPED: u32 = 1 << 3;
    /// An input was refused; the output is the safe hover command.
    pub const INPUT_REJECTED: u32 = 1 << 4;
    /// Measured pitch at ±π/2; the output is the safe hover command.
    pub const GIMBAL_LOCK: u32 = 1 << 5;
    /// Something non-finite appeared inside the step; safe hover command.
    pub const NUMERIC_FAULT: u32 = 1 << 6;
    /// The estimator skipped a filter update (`Estimate::skipped`); the
    /// command was computed as usual.
    pub const ESTIMATOR_SKIPPED: u32 = 1 << 7;
    /// The healthy rotors cannot deliver roll, pitch and hover thrust
    /// ([`Controller::set_rotor_health`]); the output is the safe command.
    pub const CONTROL_LOST: u32 = 1 << 8;
    /// A converged payload estimate outside the physical bounds
    /// (`ControllerConfig::payload_limits`) was refused; the payload in use
    /// is unchanged (`identify_payload`).
    pub const PAYLOAD_REJECTED: u32 = 1 << 9;
    /// The saturated allocation spent its fixed step budget
    /// (`allocation::lp::MAX_LP_STEPS` per stage) and commands the best
    /// feasible rotor speeds it reached; never seen on the tested problems.
    pub const ALLOCATION_CAPPED: u32 = 1 << 10;
    /// Every bit with its name, in bit order: the one list the front ends
    /// report flags by.
    pub const NAMES: [(u32, &'static str); 11] = [
        (Self::SATURATED, "saturated"),
        (Self::THRUST_FLOOR, "thrust_floor"),
        (Self::TILT_LIMITED, "tilt_limited"),
        (Self::ASIN_CLAMPED, "asin_clamped"),
        (Self::INPUT_REJECTED, "input_rejected"),
        (Self::GIMBAL_LOCK, "gimbal_lock"),
        (Self::NUMERIC_FAULT, "numeric_fault"),
        (Self::ESTIMATOR_SKIPPED, "estimator_skipped"),
        (Self::CONTROL_LOST, "control_lost"),
        (Self::PAYLOAD_REJECTED, "payload_rejected"),
        (Self::ALLOCATION_CAPPED, "allocation_capped"),
    ];

    /// True when `bit` is set.
    pub fn has(&self, bit: u32) -> bool {
        self.0 & bit != 0
    }
    fn set(&mut self, bit: u32) {
        self.0 |= bit;
    }
}

/// Reference of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Setpoint {
    /// `p_d`, NED, m.
    pub position_n: Vec3,
    /// `ṗ_d`, NED, m/s.
    pub velocity_n: Vec3,
    /// `p̈_d`, NED, m/s².
    pub accel_n: Vec3,
    /// `ψ_d`, rad.
    pub yaw: Real,
    /// `ψ̇_d`, rad/s.
    pub yaw_rate: Real,
    /// `ψ̈_d`, rad/s².
    pub yaw_accel: Real,
}

/// Longest measurement delay the controller can account for, steps.
pub const MAX_DELAY_STEPS: usize = 32;

/// Everything one step produced; each term's contribution is kept.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// Rotor speeds sent to the ESCs (after the lead of `rotor_lead_tau`),
    /// rad/s, rotor order, within `[min_speed, max_speed]` (a failed rotor
    /// at `min_speed`; slots past the count 0).
    pub rotor_speeds: [Real; MAX_ROTORS],
    /// The speeds the rotor model ([`crate::rotor`]) predicts delivered
    /// over this step for this command, rad/s, eq22 order (the command
    /// itself for ideal rotors).
    pub delivered_speeds: [Real; MAX_ROTORS],
    /// The integral contributions `(a_x, a_y, a_z, a_ψ)` used in this step,
    /// m/s² (NED, in `ν1`) and rad/s² (in `ν2`); zero without integral.
    pub integral: [Real; 4],
    /// What happened ([`ControlStatus`] bits).
    pub status: ControlStatus,
    /// The refused input, when `INPUT_REJECTED` is set.
    pub error: Option<InputError>,
    /// `ν1` of eq32, m/s², NED.
    pub nu1: Vec3,
    /// `ν2` of eq32, rad/s².
    pub nu2: Vec3,
    /// Desired attitude `Φ_d`, rad.
    pub euler_d: Vec3,
    /// Its rate `Φ̇_d`, rad/s.
    pub euler_rate_d: Vec3,
    /// Its acceleration `Φ̈_d`, rad/s².
    pub euler_accel_d: Vec3,
    /// Demanded thrust `F_t` (eq24), N.
    pub thrust: Real,
    /// Demanded body torque `τ` (eq28), N m, Σ_B.
    pub torque_b: Vec3,
    /// eq28 term `I_b T⁻¹(ν2 − Ṫ ω)`, N m, Σ_B.
    pub torque_linearising_b: Vec3,
    /// eq28 term `ω × I_b ω`, N m, Σ_B.
    pub torque_gyro_b: Vec3,
    /// eq28 term `−τ̂` (zero without `compensate`), N m, Σ_B.
    pub torque_compensation_b: Vec3,
    /// `F̂_dis` as estimated (eq20), N, NED (used only if compensating).
    pub f_dis_hat_n: Vec3,
    /// `τ̂_dis` as estimated (eq21 or exact), N m, Σ_B (used only if
    /// compensating).
    pub tau_dis_hat_b: Vec3,
    /// The unmodelled force estimate `F_u`, N, NED; computed (and used)
    /// only with `reject_unmodelled`, zero otherwise.
    pub f_unmodelled_n: Vec3,
    /// The unmodelled torque estimate `τ_u`, N m, Σ_B; as `f_unmodelled_n`.
    pub tau_unmodelled_b: Vec3,
    /// What allocation did not deliver.
    pub saturation: Saturation,
    /// The 12-state error `x`.
    pub x: [Real; 12],
}

/// Estimator + outer loop + attitude loop + allocation, in fixed memory.
#[derive(Debug, Clone, Copy)]
pub struct Controller {
    k: GainMatrix,
    cfg: ControllerConfig,
    /// Holds the one copy of the model ([`Controller::model`] reads it here).
    estimator: DisturbanceEstimator,
    allocator: Allocator,
    hover_speeds: [Real; MAX_ROTORS],
    position: PositionLoop,
    reference: AttitudeReference,
    integral: Integral,
    /// The lead, the rotor model and its predictions (`rotors.rs`).
    rotors: RotorCommands,
    last: ControlOutput,
    /// The axes lost at hover with the current rotor health
    /// ([`Allocator::hover_lost`] bits).
    lost: u32,
    /// The payload in use ([`Controller::set_payload`]): the holding link
    /// (0-based) with its nominal parameters, `None` for the nominal model.
    payload_nominal: Option<(usize, LinkParams)>,
    /// `θ = (m_p, m_p c_p)` of that payload (kg, kg m, Σ_j); zero without.
    payload_theta: Theta,
    /// The payload estimator of `identify_payload` (kept, unused, without).
    payload: PayloadFilter,
}

/// The hover command of `model`: thrust `m_s g`, zero torque.
fn hover_speeds(allocator: &Allocator, model: &Model) -> [Real; MAX_ROTORS] {
    let (hover, _) = allocator.allocate(&Wrench {
        thrust: model.mass_total() * model.gravity(),
        torque_b: Vec3::zeros(),
    });
    hover.into()
}

/// The 12-state error `x = (e_p, e_v, e_Φ, e_Φ̇)` of eq30.
fn error_state(e_p: &Vec3, e_v: &Vec3, e_att: &Vec3, e_rate: &Vec3) -> SVector<Real, 12> {
    let mut x = SVector::<Real, 12>::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(e_p);
    x.fixed_rows_mut::<3>(3).copy_from(e_v);
    x.fixed_rows_mut::<3>(6).copy_from(e_att);
    x.fixed_rows_mut::<3>(9).copy_from(e_rate);
    x
}

/// The wrench the model does not explain, from the estimator's bias states
/// (`ControllerConfig::reject_unmodelled`): `[F_u; τ_u] = M_O [Rᵀ b_v; b_ω]`,
/// `F_u` rotated to NED (N), `τ_u` in Σ_B (N m).
fn unmodelled_wrench(model: &Model, est: &Estimate, trig: &EulerTrig) -> (Vec3, Vec3) {
    let rot = trig.rotation();
    let mut acc_u = SVector::<Real, 6>::zeros();
    acc_u
        .fixed_rows_mut::<3>(0)
        .copy_from(&crate::math::mat_vec(
            &rot.transpose(),
            &est.unmodelled_v_dot_n,
        ));
    acc_u
        .fixed_rows_mut::<3>(3)
        .copy_from(&est.unmodelled_omega_dot_b);
    let wrench_u = spatial_inertia(model, &est.inertia) * acc_u;
    let f = crate::math::mat_vec(&rot, &wrench_u.fixed_rows::<3>(0).into_owned());
    let t: Vec3 = wrench_u.fixed_rows::<3>(3).into_owned();
    (f, t)
}

impl Controller {
    /// Validate gains and options and build.
    pub fn new(model: &Model, k: &GainMatrix, cfg: ControllerConfig) -> Result<Self, ConfigError> {
        if !crate::validate::all_finite(k.as_slice()) {
            return Err(ConfigError::new(ConfigOption::Gains, ErrorKind::NonFinite));
        }
        cfg.validate()?;
        let estimator = DisturbanceEstimator::new(model, cfg.dt, cfg.form, cfg.noise)?;
        let link = (cfg.payload_link > 0).then_some(cfg.payload_link as usize);
        let payload = PayloadFilter::new(model, cfg.dt, link, cfg.payload)?;
        let allocator = Allocator::new(model.rotors());
        let hover_speeds = hover_speeds(&allocator, model);
        let ms = model.mass_total();
        Ok(Self {
            k: *k,
            cfg,
            estimator,
            allocator,
            hover_speeds,
            position: PositionLoop::new(ms, model.gravity(), cfg.max_tilt, cfg.max_position_error),
            reference: AttitudeReference::new(ms, cfg.dt, cfg.derivative_tau, cfg.accel_tau),
            integral: Integral::new(
                k,
                cfg.integral_gain,
                cfg.integral_limit,
                cfg.dt,
                cfg.tilt_integral_ratio(),
            ),
            rotors: RotorCommands::new(model.rotors(), cfg.dt, cfg.rotor_lead_tau, hover_speeds),
            last: ControlOutput::default(),
            lost: 0,
            payload_nominal: None,
            payload_theta: Theta::zeros(),
            payload,
        })
    }

    /// Rotor i has failed where bit i of `healthy` is clear (bits past the
    /// rotor count ignored; all set = every rotor healthy): allocation and
    /// the estimator's rotor model drop it, the hover command is
    /// recomputed, and the axes lost at hover (at the weight of the model in
    /// use now) are returned ([`lost`] bits, [`Controller::lost_axes`]).
    /// When roll, pitch or thrust is lost every step reports
    /// [`ControlStatus::CONTROL_LOST`] with the safe command. Kept by
    /// [`Controller::reset`].
    pub fn set_rotor_health(&mut self, healthy: u32) -> u32 {
        let model = *self.estimator.model();
        self.allocator = Allocator::new(model.rotors()).with_health(healthy);
        self.estimator.set_rotor_health(healthy);
        self.hover_speeds = hover_speeds(&self.allocator, &model);
        self.lost = self
            .allocator
            .hover_lost(model.mass_total() * model.gravity());
        self.lost
    }

    /// The axes lost at hover with the current rotor health ([`lost`] bits).
    pub fn lost_axes(&self) -> u32 {
        self.lost
    }

    /// Bit i set: rotor i is healthy.
    pub fn rotor_health(&self) -> u32 {
        self.allocator.health()
    }

    /// Forget all state (estimator, references, integral, rotor speeds,
    /// last command, the payload estimator's; the payload in use stays).
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.payload.reset();
        self.rotors.reset(self.hover_speeds);
        self.integral.reset();
        self.reference.reset();
        self.last = ControlOutput::default();
    }

    /// The platform.
    pub fn model(&self) -> &Model {
        self.estimator.model()
    }
    /// The gain `K` of eq32.
    pub fn gains(&self) -> &GainMatrix {
        &self.k
    }
    /// The options.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }
    /// The output of the last step.
    pub fn last(&self) -> &ControlOutput {
        &self.last
    }
    /// The safe command: hover thrust, zero torque.
    pub fn hover_speeds(&self) -> &[Real; MAX_ROTORS] {
        &self.hover_speeds
    }

    fn safe(&mut self, status: u32, error: Option<InputError>) -> &ControlOutput {
        let mut out = ControlOutput {
            rotor_speeds: self.hover_speeds,
            error,
            thrust: self.estimator.model().mass_total() * self.estimator.model().gravity(),
            ..ControlOutput::default()
        };
        out.status.set(status);
        out.delivered_speeds = self.rotors.remember(&self.hover_speeds);
        out.integral = self.integral.state();
        self.last = out;
        &self.last
    }

    /// One estimate-and-control step. `meas.rotor_speeds` may be `None`:
    /// the controller then uses the speeds its rotor model predicts from
    /// its own commands (for the step `delay_steps` back). Never panics; a
    /// bad input gives the safe hover command and `INPUT_REJECTED`.
    pub fn step(&mut self, meas: &Measurement, sp: &Setpoint) -> ControlOutput {
        *self.step_ref(meas, sp)
    }

    /// [`Controller::step`] returning its output by reference (the one in
    /// [`Controller::last`]): no copy of the whole output, for a caller
    /// that reads a few fields (the rotor speeds, the status).
    pub fn step_ref(&mut self, meas: &Measurement, sp: &Setpoint) -> &ControlOutput {
        if self.lost & (lost::ROLL | lost::PITCH | lost::THRUST) != 0 {
            return self.safe(ControlStatus::CONTROL_LOST, None);
        }
        if let Err(e) = sp.check() {
            return self.safe(ControlStatus::INPUT_REJECTED, Some(e));
        }
        if let Err(e) = meas.check(self.estimator.model().n_links()) {
            return self.safe(ControlStatus::INPUT_REJECTED, Some(e));
        }
        // Without measured speeds, the command that acted (finite: see
        // below), passed on its own rather than in a copy of `meas`.
        let speeds = meas
            .rotor_speeds
            .or_else(|| self.rotors.delivered_at(self.cfg.delay_steps as usize));
        let m = meas;
        let trig = EulerTrig::new(&m.euler);
        // The estimate is written in place in the estimator: no copy of it.
        // ω × I_b ω at the measured rate: the estimator's model and eq28.
        let gyro_b = crate::dynamics::uav_gyro_b(self.estimator.model(), &m.omega_b);
        let res = self
            .estimator
            .update_checked(m, speeds.as_ref(), &trig, Some(&gyro_b));
        if let Err(e) = res {
            return self.safe(ControlStatus::INPUT_REJECTED, Some(e));
        }
        let (t_mat, t_inv) = match trig.euler_rate_matrix() {
            Ok(t) => (t, trig.euler_rate_matrix_inv()),
            Err(e) => return self.safe(ControlStatus::GIMBAL_LOCK, Some(e)),
        };
        let mut payload_status = ControlStatus::default();
        if self.cfg.identify_payload {
            let filled = Measurement {
                rotor_speeds: speeds,
                ..*m
            };
            self.identify(&filled, &trig, &mut payload_status);
        }
        // The law writes `last` in place, returned by reference (`step`
        // copies it once).
        self.law(m, sp, &trig, (&t_mat, &t_inv), &gyro_b);
        self.last.status.0 |= payload_status.0;
        let out = &self.last;
        let finite = out.rotor_speeds.iter().all(|v| v.is_finite())
            && crate::validate::all_finite(out.x.as_slice())
            && out.thrust.is_finite();
        if !finite {
            self.reset();
            return self.safe(ControlStatus::NUMERIC_FAULT, None);
        }
        // The lead (`rotor_lead_tau`) on the model's own prediction, and
        // the model then run on what is sent (docs/derivations.md#lead).
        let command = self.rotors.lead(&self.last.rotor_speeds);
        self.last.rotor_speeds = command;
        self.last.delivered_speeds = self.rotors.remember(&command);
        &self.last
    }

    /// `(F̂, τ̂)` used in eq24 and eq28 (`ControllerConfig::compensate`,
    /// `reject_unmodelled`) and the unmodelled wrench `(F_u, τ_u)`.
    fn compensation(&self, est: &Estimate, trig: &EulerTrig) -> ((Vec3, Vec3), (Vec3, Vec3)) {
        let (f_u, tau_u) = if self.cfg.reject_unmodelled {
            unmodelled_wrench(self.estimator.model(), est, trig)
        } else {
            (Vec3::zeros(), Vec3::zeros())
        };
        let d = &est.disturbance;
        let (f_d, tau_d) = if self.cfg.compensate_angular_acceleration {
            (d.f_dis_n, d.tau_dis_b)
        } else {
            (
                d.f_dis_n - d.f_angular_accel_n,
                d.tau_dis_b - d.tau_inertial_b,
            )
        };
        let hat = match (self.cfg.compensate, self.cfg.reject_unmodelled) {
            (true, false) => (f_d, tau_d),
            (true, true) => (
                f_d + f_u,
                tau_d + tau_u * self.cfg.unmodelled_torque_fraction,
            ),
            (false, _) => (Vec3::zeros(), Vec3::zeros()),
        };
        (hat, (f_u, tau_u))
    }

    /// The control law after the estimator: the position loop with the
    /// previous attitude reference, the new reference, the attitude loop
    /// with it, allocation; the output is written to `last`.
    fn law(
        &mut self,
        m: &Measurement,
        sp: &Setpoint,
        trig: &EulerTrig,
        (t_mat, t_inv): (&Mat3, &Mat3),
        gyro_b: &Vec3,
    ) {
        // The estimator's estimate of this step, in place.
        let est = self.estimator.estimate();
        let ((f_hat, tau_hat), (f_unmodelled_n, tau_unmodelled_b)) = self.compensation(est, trig);
        let omega = m.omega_b;
        let euler_rate = crate::math::mat_vec(t_mat, &omega);
        let (e_p, e_v, e_p_bounded) =
            self.position
                .errors(&m.position_n, &m.velocity_n, &sp.position_n, &sp.velocity_n);
        // Outer loop with the previous attitude reference.
        let prev = self.reference.previous(sp.yaw);
        let e_rate_prev = euler_rate - prev.rate;
        let e_att_prev = attitude_error(&m.euler, &prev.euler);
        let x_prev = error_state(&e_p, &e_v, &e_att_prev, &e_rate_prev);
        let (a_int, a_int_yaw) = self.integral.contribution();
        let integral = self.integral.state();
        let mut nu1 = position::nu1(&self.k, &x_prev, &sp.accel_n);
        if self.integral.on() {
            nu1 += a_int;
        }
        let demand = self.position.force(&f_hat, &nu1);
        let mut status = demand.status;
        if est.skipped.any() {
            status.set(ControlStatus::ESTIMATOR_SKIPPED);
        }
        let input = ReferenceInput {
            f: demand.f,
            tilt_limited: demand.tilt_limited,
            f_hat,
            v_dot_n: est.v_dot_n,
            e_v,
            e_rate_prev,
        };
        let (thrust, desired, clamped) = self.reference.update(&self.k, sp, &input);
        if clamped {
            status.set(ControlStatus::ASIN_CLAMPED);
        }
        // Attitude loop with the current reference.
        let e_att = attitude_error(&m.euler, &desired.euler);
        let x = error_state(&e_p, &e_v, &e_att, &(euler_rate - desired.rate));
        let mut nu2 = attitude::nu2(&self.k, &x, &desired.accel);
        // Zero while the integrals are off (their states never leave zero).
        let [a_roll, a_pitch] = self.integral.tilt();
        nu2 += Vec3::new(a_roll, a_pitch, a_int_yaw);
        let t_dot = trig
            .euler_rate_matrix_dot(&euler_rate)
            .unwrap_or(Mat3::zeros());
        // eq28's inertia: the UAV's, or the whole vehicle's without the
        // `ω̇_b` terms (docs/derivations.md#whole-inertia).
        let model = self.estimator.model();
        let ib = if self.cfg.whole_inertia() {
            let ip = &est.inertia;
            attitude::whole_inertia(
                &model.uav().inertia_b,
                &ip.i_man_b,
                &ip.r_oc_b,
                model.mass_total(),
            )
        } else {
            model.uav().inertia_b
        };
        let tq = attitude::torque(&ib, t_inv, &t_dot, &omega, gyro_b, &nu2, &tau_hat);
        let torque_b = tq.total_b;
        let (speeds, saturation, capped) = self
            .allocator
            .allocate_bounded(&Wrench { thrust, torque_b });
        if saturation.any() {
            status.set(ControlStatus::SATURATED);
        }
        if capped {
            status.set(ControlStatus::ALLOCATION_CAPPED);
        }
        self.reference.finish(desired, nu2);
        let limits = StepLimits {
            status,
            f: demand.f,
            saturation,
            position_bounded: e_p_bounded,
        };
        self.integral
            .update(&e_p, e_att.z, [e_att.x, e_att.y], &limits);
        self.last = ControlOutput {
            rotor_speeds: speeds.into(),
            delivered_speeds: speeds.into(),
            integral,
            status,
            error: None,
            nu1,
            nu2,
            euler_d: desired.euler,
            euler_rate_d: desired.rate,
            euler_accel_d: desired.accel,
            thrust,
            torque_b,
            torque_linearising_b: tq.linearising_b,
            torque_gyro_b: tq.gyro_b,
            torque_compensation_b: tq.compensation_b,
            f_dis_hat_n: est.disturbance.f_dis_n,
            tau_dis_hat_b: est.disturbance.tau_dis_b,
            f_unmodelled_n,
            tau_unmodelled_b,
            saturation,
            x: x.into(),
        };
    }
}

#[cfg(test)]
mod tests;

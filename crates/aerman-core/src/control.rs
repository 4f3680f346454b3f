//! The hierarchical controller (Section III-B-2/3): outer position loop
//! `ν = K x + (p̈_d, Φ̈_d)` (eq32), thrust and desired roll/pitch from eq24
//! (derived as in NOTES.md, not eq27 as printed), the feedback-linearising
//! torque of eq28 with `−τ̂_dis`, and eq22 allocation.
//!
//! State `x = (e_p, e_v, e_Φ, e_Φ̇)` (eq30), `e = actual − desired`, NED and
//! Euler rates. The rows of `K` for `ν1` are evaluated with the previous
//! step's `Φ_d` (the attitude reference they help define), the rows for `ν2`
//! with the current one. The desired attitude's rate is fed forward
//! analytically from the estimated acceleration `v̇_b` (through `ν̇1 = K₁ ẋ`);
//! its acceleration, and the rate of `F̂_dis`, by filtered differences.

use crate::allocation::{Allocator, Saturation, Wrench, N_ROTORS};
use crate::disturbance::TauForm;
use crate::error::{ConfigError, ConfigOption, ErrorKind, Input, InputError};
use crate::estimator::{
    check_input, spatial_inertia, validate_dt, DisturbanceEstimator, Estimate, EstimatorNoise,
    Measurement,
};
use crate::model::Model;
use crate::rotation::EulerTrig;
use crate::{math, Mat3, Real, Vec3};
use nalgebra::{SMatrix, SVector};

/// State feedback gain of eq32: `u = K x`, rows `(ν1, ν2)`, columns
/// `(e_p, e_v, e_Φ, e_Φ̇)`.
pub type GainMatrix = SMatrix<Real, 6, 12>;

/// Status bits of one control step (0 = nominal).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ControlStatus(pub u32);

impl ControlStatus {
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
    /// `ψ_d`, rad; its rate (rad/s) and acceleration (rad/s²).
    pub yaw: Real,
    pub yaw_rate: Real,
    pub yaw_accel: Real,
}

/// Longest measurement delay the controller can account for, steps.
pub const MAX_DELAY_STEPS: usize = 32;

/// Controller options, validated by [`Controller::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// Loop step, s.
    pub dt: Real,
    /// Use `F̂_dis` in eq24 and `−τ̂_dis` in eq28.
    pub compensate: bool,
    /// With `compensate`, also cancel the wrench the model does not explain
    /// (the estimator's bias states: payload, a weak rotor, wind), a
    /// disturbance observer beyond the paper: `[F_u; τ_u] = M_O [Rᵀ b_v; b_ω]`
    /// with `M_O` the system's spatial inertia about O (Σ_B), `F_u` then
    /// rotated to NED.
    pub reject_unmodelled: bool,
    /// eq21 or the exact form for `τ̂_dis`.
    pub form: TauForm,
    /// Estimator noise model.
    pub noise: EstimatorNoise,
    /// Largest desired tilt, rad.
    pub max_tilt: Real,
    /// Largest position error fed to `K`, m (the error vector is scaled
    /// down to this norm). A linear outer loop behind a tilt limit overshoots
    /// a far set point (a 15 m step overshot by 10 m in MuJoCo); with the
    /// error bounded, the approach speed is bounded by about
    /// `k_p e_max / k_d` and the vehicle can brake within the tilt limit.
    pub max_position_error: Real,
    /// Time constant of the filtered differences (Φ̈_d, dF̂/dt), s.
    pub derivative_tau: Real,
    /// Known measurement latency, in steps (≤ [`MAX_DELAY_STEPS`]): the
    /// estimator's model is then fed the rotor command that was acting when
    /// the measurement was taken, not the latest one.
    pub delay_steps: u32,
    /// Time constant of the low-pass on `v̇_b` used for `Φ̇_d`, s: `v̇` of O
    /// responds at once to the torque (through `ω̇ × r_oc`), so an unfiltered
    /// feed-forward closes a one-step loop through the attitude reference.
    pub accel_tau: Real,
}

impl ControllerConfig {
    /// Check every option once; the error names the option. `max_tilt` in
    /// (0, 1.5) rad, `max_position_error` > 0, `derivative_tau` and
    /// `accel_tau` ≥ 0, `delay_steps` ≤ [`MAX_DELAY_STEPS`], `dt` in (0, 1]
    /// s and every noise figure > 0; all finite.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |option, kind| Err(ConfigError::new(option, kind));
        validate_dt(self.dt)?;
        if !self.max_tilt.is_finite() {
            return bad(ConfigOption::MaxTilt, ErrorKind::NonFinite);
        }
        if !(self.max_tilt > 0.0 && self.max_tilt < 1.5) {
            return bad(ConfigOption::MaxTilt, ErrorKind::BadRange);
        }
        if !self.max_position_error.is_finite() {
            return bad(ConfigOption::MaxPositionError, ErrorKind::NonFinite);
        }
        if self.max_position_error <= 0.0 {
            return bad(ConfigOption::MaxPositionError, ErrorKind::NotPositive);
        }
        for (option, tau) in [
            (ConfigOption::DerivativeTau, self.derivative_tau),
            (ConfigOption::AccelTau, self.accel_tau),
        ] {
            if !tau.is_finite() {
                return bad(option, ErrorKind::NonFinite);
            }
            if tau < 0.0 {
                return bad(option, ErrorKind::BadRange);
            }
        }
        if self.delay_steps as usize > MAX_DELAY_STEPS {
            return bad(ConfigOption::DelaySteps, ErrorKind::BadRange);
        }
        self.noise.validate()
    }
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            compensate: true,
            reject_unmodelled: false,
            delay_steps: 0,
            form: TauForm::Paper,
            noise: EstimatorNoise::default(),
            max_tilt: 0.6,
            max_position_error: 1.0,
            derivative_tau: 0.05,
            accel_tau: 0.02,
        }
    }
}

/// Everything one step produced; each term's contribution is kept.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// Rotor speeds, rad/s, eq22 order, within `[min_speed, max_speed]`.
    pub rotor_speeds: [Real; N_ROTORS],
    pub status: ControlStatus,
    /// The refused input, when `INPUT_REJECTED` is set.
    pub error: Option<InputError>,
    /// `ν1` (m/s², NED) and `ν2` (rad/s²).
    pub nu1: Vec3,
    pub nu2: Vec3,
    /// Desired attitude `Φ_d`, its rate and acceleration.
    pub euler_d: Vec3,
    pub euler_rate_d: Vec3,
    pub euler_accel_d: Vec3,
    /// Demanded thrust (N) and body torque (N m, Σ_B).
    pub thrust: Real,
    pub torque_b: Vec3,
    /// eq28 terms: `I_b T⁻¹(ν2 − Ṫ ω)`, `ω × I_b ω`, `−τ̂_dis`.
    pub torque_linearising_b: Vec3,
    pub torque_gyro_b: Vec3,
    pub torque_compensation_b: Vec3,
    /// `F̂_dis` (NED) and `τ̂_dis` (Σ_B) as estimated (used only if compensating).
    pub f_dis_hat_n: Vec3,
    pub tau_dis_hat_b: Vec3,
    /// The unmodelled wrench estimate `F_u` (NED), `τ_u` (Σ_B); computed
    /// (and used) only with `reject_unmodelled`, zero otherwise.
    pub f_unmodelled_n: Vec3,
    pub tau_unmodelled_b: Vec3,
    /// What allocation did not deliver.
    pub saturation: Saturation,
    /// The 12-state error `x`.
    pub x: [Real; 12],
}

/// Estimator + outer loop + attitude loop + allocation, in fixed memory.
#[derive(Debug, Clone, Copy)]
pub struct Controller {
    model: Model,
    k: GainMatrix,
    cfg: ControllerConfig,
    estimator: DisturbanceEstimator,
    allocator: Allocator,
    hover_speeds: [Real; N_ROTORS],
    /// `tan(max_tilt)`, once.
    tan_max_tilt: Real,
    /// Past commands, newest at `history_head`; `history_len` valid entries.
    history: [[Real; N_ROTORS]; MAX_DELAY_STEPS + 1],
    history_head: usize,
    history_len: usize,
    euler_d_prev: Option<Vec3>,
    euler_rate_d_prev: Vec3,
    euler_accel_d: Vec3,
    f_hat_prev: Option<Vec3>,
    f_hat_rate: Vec3,
    nu2_prev: Vec3,
    v_dot_filt: Option<Vec3>,
    last: ControlOutput,
}

/// Wrap an angle to (−π, π].
pub fn wrap_pi(a: Real) -> Real {
    let two_pi = 2.0 * core::f64::consts::PI;
    let mut x = a % two_pi;
    if x > core::f64::consts::PI {
        x -= two_pi;
    } else if x <= -core::f64::consts::PI {
        x += two_pi;
    }
    x
}

/// eq24 solved for thrust and attitude: `F_t R(φ_d, θ_d, ψ_d) e3 = f`.
/// Returns `(F_t, φ_d, θ_d, asin clamped)`; `f` must have `f_z > 0`.
pub fn thrust_attitude(f: &Vec3, yaw_d: Real) -> (Real, Real, Real, bool) {
    thrust_attitude_sc(f, math::sin_cos(yaw_d))
}

/// [`thrust_attitude`] with `(sin ψ_d, cos ψ_d)` given.
fn thrust_attitude_sc(f: &Vec3, (sp, cp): (Real, Real)) -> (Real, Real, Real, bool) {
    let ft = f.norm();
    let b = f / ft;
    let s = b.x * sp - b.y * cp;
    let clamped = !(-1.0..=1.0).contains(&s);
    let phi = math::asin(math::clamp(s, -1.0, 1.0));
    let theta = math::atan2(b.x * cp + b.y * sp, b.z);
    (ft, phi, theta, clamped)
}

/// Time derivative of `(φ_d, θ_d)` of [`thrust_attitude`] along `ḟ`, `ψ̇_d`.
fn thrust_attitude_rate(
    f: &Vec3,
    f_dot: &Vec3,
    (sp, cp): (Real, Real),
    yaw_rate: Real,
) -> (Real, Real) {
    let ft = f.norm();
    let b = f / ft;
    let b_dot = (f_dot - b * b.dot(f_dot)) / ft;
    let s = b.x * sp - b.y * cp;
    let s_dot = b_dot.x * sp - b_dot.y * cp + (b.x * cp + b.y * sp) * yaw_rate;
    let c = math::sqrt((1.0 - s * s).max(1e-12));
    let u = b.x * cp + b.y * sp;
    let u_dot = b_dot.x * cp + b_dot.y * sp + (-b.x * sp + b.y * cp) * yaw_rate;
    let w = b.z;
    let w_dot = b_dot.z;
    let den = (u * u + w * w).max(1e-12);
    (s_dot / c, (w * u_dot - u * w_dot) / den)
}

impl Controller {
    /// Validate gains and options and build.
    pub fn new(model: &Model, k: &GainMatrix, cfg: ControllerConfig) -> Result<Self, ConfigError> {
        if !crate::all_finite(k.as_slice()) {
            return Err(ConfigError::new(ConfigOption::Gains, ErrorKind::NonFinite));
        }
        cfg.validate()?;
        let estimator = DisturbanceEstimator::new(model, cfg.dt, cfg.form, cfg.noise)?;
        let allocator = Allocator::new(model.rotors());
        let (hover, _) = allocator.allocate(&Wrench {
            thrust: model.mass_total() * model.gravity(),
            torque_b: Vec3::zeros(),
        });
        let hover_speeds: [Real; N_ROTORS] = hover.into();
        Ok(Self {
            model: *model,
            k: *k,
            cfg,
            estimator,
            allocator,
            hover_speeds,
            tan_max_tilt: {
                let (s, c) = math::sin_cos(cfg.max_tilt);
                s / c
            },
            history: [[0.0; N_ROTORS]; MAX_DELAY_STEPS + 1],
            history_head: 0,
            history_len: 0,
            euler_d_prev: None,
            euler_rate_d_prev: Vec3::zeros(),
            euler_accel_d: Vec3::zeros(),
            f_hat_prev: None,
            f_hat_rate: Vec3::zeros(),
            nu2_prev: Vec3::zeros(),
            v_dot_filt: None,
            last: ControlOutput::default(),
        })
    }

    /// Forget all state (estimator, references, last command).
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.history_len = 0;
        self.euler_d_prev = None;
        self.euler_rate_d_prev = Vec3::zeros();
        self.euler_accel_d = Vec3::zeros();
        self.f_hat_prev = None;
        self.f_hat_rate = Vec3::zeros();
        self.nu2_prev = Vec3::zeros();
        self.v_dot_filt = None;
        self.last = ControlOutput::default();
    }

    pub fn model(&self) -> &Model {
        &self.model
    }
    pub fn gains(&self) -> &GainMatrix {
        &self.k
    }
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }
    /// The output of the last step.
    pub fn last(&self) -> &ControlOutput {
        &self.last
    }
    /// The safe command: hover thrust, zero torque.
    pub fn hover_speeds(&self) -> &[Real; N_ROTORS] {
        &self.hover_speeds
    }

    fn safe(&mut self, status: u32, error: Option<InputError>) -> ControlOutput {
        let mut out = ControlOutput {
            rotor_speeds: self.hover_speeds,
            error,
            thrust: self.model.mass_total() * self.model.gravity(),
            ..ControlOutput::default()
        };
        out.status.set(status);
        self.remember(self.hover_speeds);
        self.last = out;
        out
    }

    /// One estimate-and-control step. `meas.rotor_speeds` may be `None`:
    /// the controller then uses its own last command. Never panics; a bad
    /// input gives the safe hover command and `INPUT_REJECTED`.
    pub fn step(&mut self, meas: &Measurement, sp: &Setpoint) -> ControlOutput {
        let sp_vals = [
            sp.position_n.x,
            sp.position_n.y,
            sp.position_n.z,
            sp.velocity_n.x,
            sp.velocity_n.y,
            sp.velocity_n.z,
            sp.accel_n.x,
            sp.accel_n.y,
            sp.accel_n.z,
            sp.yaw,
            sp.yaw_rate,
            sp.yaw_accel,
        ];
        if let Err(e) = check_input(Input::Setpoint, &sp_vals) {
            return self.safe(ControlStatus::INPUT_REJECTED, Some(e));
        }
        let mut m = *meas;
        if m.rotor_speeds.is_none() {
            m.rotor_speeds = self.command_at_measurement();
        }
        if let Err(e) = m.check(self.model.n_links()) {
            return self.safe(ControlStatus::INPUT_REJECTED, Some(e));
        }
        let trig = EulerTrig::new(&m.euler);
        let est = match self.estimator.update_checked(&m, &trig) {
            Ok(e) => e,
            Err(e) => return self.safe(ControlStatus::INPUT_REJECTED, Some(e)),
        };
        let (t_mat, t_inv) = match trig.euler_rate_matrix() {
            Ok(t) => (t, trig.euler_rate_matrix_inv()),
            Err(e) => return self.safe(ControlStatus::GIMBAL_LOCK, Some(e)),
        };
        let out = self.law(&m, sp, &est, &trig, &t_mat, &t_inv);
        let finite = out.rotor_speeds.iter().all(|v| v.is_finite())
            && crate::all_finite(out.x.as_slice())
            && out.thrust.is_finite();
        if !finite {
            self.reset();
            return self.safe(ControlStatus::NUMERIC_FAULT, None);
        }
        self.remember(out.rotor_speeds);
        self.last = out;
        out
    }

    /// The command acting `delay_steps` steps before the latest one (the
    /// one the measurement saw), or the latest if the history is shorter.
    fn command_at_measurement(&self) -> Option<[Real; N_ROTORS]> {
        if self.history_len == 0 {
            return None;
        }
        let back = (self.cfg.delay_steps as usize).min(self.history_len - 1);
        let idx = (self.history_head + MAX_DELAY_STEPS + 1 - back) % (MAX_DELAY_STEPS + 1);
        self.history.get(idx).copied()
    }

    fn remember(&mut self, speeds: [Real; N_ROTORS]) {
        self.history_head = (self.history_head + 1) % (MAX_DELAY_STEPS + 1);
        if let Some(slot) = self.history.get_mut(self.history_head) {
            *slot = speeds;
        }
        self.history_len = (self.history_len + 1).min(MAX_DELAY_STEPS + 1);
    }

    fn law(
        &mut self,
        m: &Measurement,
        sp: &Setpoint,
        est: &Estimate,
        trig: &EulerTrig,
        t_mat: &Mat3,
        t_inv: &Mat3,
    ) -> ControlOutput {
        let mut status = ControlStatus::default();
        let ms = self.model.mass_total();
        let g = self.model.gravity();
        let dt = self.cfg.dt;
        let (f_unmodelled_n, tau_unmodelled_b) = if self.cfg.reject_unmodelled {
            let rot = trig.rotation();
            let mut acc_u = SVector::<Real, 6>::zeros();
            acc_u
                .fixed_rows_mut::<3>(0)
                .copy_from(&(rot.transpose() * est.unmodelled_v_dot_n));
            acc_u
                .fixed_rows_mut::<3>(3)
                .copy_from(&est.unmodelled_omega_dot_b);
            let wrench_u = spatial_inertia(&self.model, &est.inertia) * acc_u;
            let f: Vec3 = rot * wrench_u.fixed_rows::<3>(0).into_owned();
            let t: Vec3 = wrench_u.fixed_rows::<3>(3).into_owned();
            (f, t)
        } else {
            (Vec3::zeros(), Vec3::zeros())
        };
        let (f_hat, tau_hat) = match (self.cfg.compensate, self.cfg.reject_unmodelled) {
            (true, false) => (est.disturbance.f_dis_n, est.disturbance.tau_dis_b),
            (true, true) => (
                est.disturbance.f_dis_n + f_unmodelled_n,
                est.disturbance.tau_dis_b + tau_unmodelled_b,
            ),
            (false, _) => (Vec3::zeros(), Vec3::zeros()),
        };
        let omega = m.omega_b;
        let euler_rate = t_mat * omega;
        let mut e_p = m.position_n - sp.position_n;
        let e_norm = e_p.norm();
        if e_norm > self.cfg.max_position_error {
            e_p *= self.cfg.max_position_error / e_norm;
        }
        let e_v = m.velocity_n - sp.velocity_n;
        let euler_d_prev = self.euler_d_prev.unwrap_or(Vec3::new(0.0, 0.0, sp.yaw));
        let err_att = |euler_d: &Vec3| {
            let mut e = m.euler - euler_d;
            e.z = wrap_pi(e.z);
            e
        };
        let build_x = |e_att: &Vec3, e_rate: &Vec3| {
            let mut x = SVector::<Real, 12>::zeros();
            x.fixed_rows_mut::<3>(0).copy_from(&e_p);
            x.fixed_rows_mut::<3>(3).copy_from(&e_v);
            x.fixed_rows_mut::<3>(6).copy_from(e_att);
            x.fixed_rows_mut::<3>(9).copy_from(e_rate);
            x
        };
        let k1 = self.k.fixed_rows::<3>(0);
        let k2 = self.k.fixed_rows::<3>(3);
        // Outer loop with the previous attitude reference.
        let x_prev = build_x(
            &err_att(&euler_d_prev),
            &(euler_rate - self.euler_rate_d_prev),
        );
        let nu1 = k1 * x_prev + sp.accel_n;
        // eq24: F_t R_d e3 = m_s g e3 + F̂ − m_s ν1 =: f
        let mut f = Vec3::new(0.0, 0.0, ms * g) + f_hat - nu1 * ms;
        let f_floor = 0.1 * ms * g;
        if f.z < f_floor {
            f.z = f_floor;
            status.set(ControlStatus::THRUST_FLOOR);
        }
        let horiz = math::sqrt(f.x * f.x + f.y * f.y);
        let max_h = f.z * self.tan_max_tilt;
        let tilt_limited = horiz > max_h;
        if tilt_limited {
            let s = max_h / horiz;
            f.x *= s;
            f.y *= s;
            status.set(ControlStatus::TILT_LIMITED);
        }
        let yaw_sc = math::sin_cos(sp.yaw);
        let (thrust, phi_d, theta_d, clamped) = thrust_attitude_sc(&f, yaw_sc);
        if clamped {
            status.set(ControlStatus::ASIN_CLAMPED);
        }
        let euler_d = Vec3::new(phi_d, theta_d, sp.yaw);
        // Desired-attitude rate: ḟ = dF̂/dt − m_s ν̇1, ν̇1 = K₁ ẋ (+ p⃛_d = 0).
        let beta = if self.cfg.accel_tau > 0.0 {
            dt / (self.cfg.accel_tau + dt)
        } else {
            1.0
        };
        let v_dot = match self.v_dot_filt {
            Some(prev) => prev + (est.v_dot_n - prev) * beta,
            None => est.v_dot_n,
        };
        self.v_dot_filt = Some(v_dot);
        let e_vdot = v_dot - sp.accel_n;
        let e_rate_now = euler_rate - self.euler_rate_d_prev;
        let e_acc = self.nu2_prev - self.euler_accel_d;
        let mut xdot = SVector::<Real, 12>::zeros();
        xdot.fixed_rows_mut::<3>(0).copy_from(&e_v);
        xdot.fixed_rows_mut::<3>(3).copy_from(&e_vdot);
        xdot.fixed_rows_mut::<3>(6).copy_from(&e_rate_now);
        xdot.fixed_rows_mut::<3>(9).copy_from(&e_acc);
        let nu1_dot = k1 * xdot;
        let alpha = if self.cfg.derivative_tau > 0.0 {
            dt / (self.cfg.derivative_tau + dt)
        } else {
            1.0
        };
        if let Some(prev) = self.f_hat_prev {
            self.f_hat_rate += ((f_hat - prev) / dt - self.f_hat_rate) * alpha;
        }
        self.f_hat_prev = Some(f_hat);
        let f_dot = if tilt_limited {
            Vec3::zeros()
        } else {
            self.f_hat_rate - nu1_dot * ms
        };
        let (phi_rate, theta_rate) = thrust_attitude_rate(&f, &f_dot, yaw_sc, sp.yaw_rate);
        let euler_rate_d = Vec3::new(phi_rate, theta_rate, sp.yaw_rate);
        if self.euler_d_prev.is_some() {
            let raw = (euler_rate_d - self.euler_rate_d_prev) / dt;
            self.euler_accel_d += (raw - self.euler_accel_d) * alpha;
        }
        self.euler_accel_d.z = sp.yaw_accel;
        let euler_accel_d = self.euler_accel_d;
        // Attitude loop with the current reference.
        let e_att = err_att(&euler_d);
        let e_rate = euler_rate - euler_rate_d;
        let x = build_x(&e_att, &e_rate);
        let nu2 = k2 * x + euler_accel_d;
        // eq28: τ = I_b T⁻¹(ν2 − Ṫ ω) + ω × I_b ω − τ̂_dis
        let t_dot = trig
            .euler_rate_matrix_dot(&euler_rate)
            .unwrap_or(Mat3::zeros());
        let ib = self.model.uav().inertia_b;
        let torque_linearising_b = ib * (t_inv * (nu2 - t_dot * omega));
        let torque_gyro_b = omega.cross(&(ib * omega));
        let torque_compensation_b = -tau_hat;
        let torque_b = torque_linearising_b + torque_gyro_b + torque_compensation_b;
        let (speeds, saturation) = self.allocator.allocate(&Wrench { thrust, torque_b });
        if saturation.any() {
            status.set(ControlStatus::SATURATED);
        }
        self.euler_d_prev = Some(euler_d);
        self.euler_rate_d_prev = euler_rate_d;
        self.nu2_prev = nu2;
        let rotor_speeds: [Real; N_ROTORS] = speeds.into();
        let xs: [Real; 12] = x.into();
        ControlOutput {
            rotor_speeds,
            status,
            error: None,
            nu1,
            nu2,
            euler_d,
            euler_rate_d,
            euler_accel_d,
            thrust,
            torque_b,
            torque_linearising_b,
            torque_gyro_b,
            torque_compensation_b,
            f_dis_hat_n: est.disturbance.f_dis_n,
            tau_dis_hat_b: est.disturbance.tau_dis_b,
            f_unmodelled_n,
            tau_unmodelled_b,
            saturation,
            x: xs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::tests::paper;

    #[test]
    fn eq24_identity() {
        let f = Vec3::new(3.0, -7.0, 45.0);
        for yaw in [-2.5, 0.0, 0.4, 3.0] {
            let (ft, phi, theta, clamped) = thrust_attitude(&f, yaw);
            assert!(!clamped);
            let r = EulerTrig::new(&Vec3::new(phi, theta, yaw)).rotation();
            assert!((r * Vec3::new(0.0, 0.0, ft) - f).norm() < 1e-12);
        }
    }

    #[test]
    fn attitude_rate_matches_finite_difference() {
        let f = Vec3::new(3.0, -7.0, 45.0);
        let fd = Vec3::new(10.0, 4.0, -3.0);
        let (yaw, yr, h) = (0.7, 0.3, 1e-6);
        let (_, p1, t1, _) = thrust_attitude(&(f + fd * h), yaw + yr * h);
        let (_, p0, t0, _) = thrust_attitude(&(f - fd * h), yaw - yr * h);
        let (pr, tr) = thrust_attitude_rate(&f, &fd, math::sin_cos(yaw), yr);
        assert!(((p1 - p0) / (2.0 * h) - pr).abs() < 1e-7);
        assert!(((t1 - t0) / (2.0 * h) - tr).abs() < 1e-7);
    }

    fn hover_measurement() -> Measurement {
        Measurement {
            position_n: Vec3::zeros(),
            velocity_n: Vec3::zeros(),
            euler: Vec3::zeros(),
            omega_b: Vec3::zeros(),
            q: [0.0, -1.5, 0.0, 0.0, 0.0, 0.0, 0.0],
            qd: [0.0; crate::MAX_LINKS],
            qdd: None,
            specific_force_b: Some(Vec3::new(0.0, 0.0, -9.81)),
            rotor_speeds: None,
        }
    }

    #[test]
    fn bad_input_gives_safe_output_and_status() {
        let m = paper();
        let mut c = Controller::new(&m, &GainMatrix::zeros(), ControllerConfig::default()).unwrap();
        let mut meas = hover_measurement();
        meas.velocity_n.x = Real::NAN;
        let out = c.step(&meas, &Setpoint::default());
        assert!(out.status.has(ControlStatus::INPUT_REJECTED));
        assert_eq!(out.rotor_speeds, *c.hover_speeds());
        meas.velocity_n.x = 0.0;
        meas.euler.y = core::f64::consts::FRAC_PI_2;
        let out = c.step(&meas, &Setpoint::default());
        assert!(out.status.has(ControlStatus::GIMBAL_LOCK));
        for w in out.rotor_speeds {
            assert!(w >= m.rotors().min_speed && w <= m.rotors().max_speed);
        }
    }

    #[test]
    fn level_hover_demands_weight() {
        let m = paper();
        let cfg = ControllerConfig {
            compensate: false,
            ..ControllerConfig::default()
        };
        let mut c = Controller::new(&m, &GainMatrix::zeros(), cfg).unwrap();
        let out = c.step(&hover_measurement(), &Setpoint::default());
        assert_eq!(out.status, ControlStatus::default());
        assert!((out.thrust - m.mass_total() * m.gravity()).abs() < 1e-9);
        assert!(out.torque_b.norm() < 1e-12);
    }
}

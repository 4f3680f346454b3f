//! Online payload identification (`docs/derivations.md#payload`): the mass
//! `m_p` and CoM `c_p` (in Σ_j, the frame of the holding link's `com_j`)
//! of a point mass held by link `j`, from the rotor wrench the model does
//! not explain. The wrench residual is linear in `θ = (m_p, m_p c_p)`
//! given the kinematics ([`regressor`]); `θ` is estimated by a Kalman
//! filter of a constant with exponential forgetting (a recursive least
//! squares), six scalar Joseph-form updates per step (force in Σ_B, then
//! the moment about O), the covariance bounded by its prior; residual and
//! regressor go through the same low-pass first (a filtered regression),
//! and an optional baseline takes the empty hover's model error off.
//!
//! - [`PayloadFilter`]: `θ`, its covariance, the convergence clock, the
//!   differences that give `ω̇_b` and `q̈`, the low-passes and the baseline;
//!   no model (the controller runs it on its own model).
//! - [`PayloadEstimator`]: a model and the filter, on measurements.
//!
//! Over 400 lines with the filter's steps (forgetting, the filtered
//! regression, the model-error baseline, the updates) and the estimate type
//! documented field by field; the options are in `config.rs`, the physics
//! in `regressor.rs`, the tests in `tests.rs`.

mod config;
mod fold;
pub mod regressor;

pub use config::{PayloadConfig, PayloadLimits, REGRESSION_TAU};

pub(crate) use fold::folded_link;

use crate::allocation::{Allocator, RotorVec, MAX_ROTORS};
use crate::arm::ArmKinematics;
use crate::error::{ConfigError, ConfigOption, ErrorKind, InputError};
use crate::estimator::{joints, JointVec, Measurement};
use crate::filter::{FilteredRate, LowPass};
use crate::inertia::InertiaParams;
use crate::model::Model;
use crate::rotation::EulerTrig;
use crate::validate::{all_finite_outlined as all_finite, validate_dt};
use crate::{math, Mat3, Real, Vec3, MAX_LINKS};
use nalgebra::{SMatrix, SVector};
pub use regressor::{predicted_wrench, LinkMotion, Regressor, Theta};

/// 4×4 covariance over `θ = (m_p, m_p c_p)`: kg², kg² m, kg² m².
pub type Mat4 = SMatrix<Real, 4, 4>;

/// Prior standard deviation of `m_p`, kg (the covariance never exceeds the
/// prior's trace: the forgetting cannot wind it up).
pub const PRIOR_MASS_STD: Real = 1.0;
/// Prior standard deviation of each component of `m_p c_p`, kg m.
pub const PRIOR_MOMENT_STD: Real = 0.1;
/// Below this mass estimate (kg) the CoM is not reported (zero) and not
/// part of the convergence criterion: `c = s/m` has no meaning there.
pub const COM_MASS_FLOOR: Real = 0.01;

/// Largest CoM distance (m) at which the quadratic moment term is evaluated
/// at the estimate (`regressor::LinkMotion::moment_quadratic`).
pub const PSEUDO_MAX_RADIUS: Real = 1.0;

/// Residual rows `(force N, moment N m)` in Σ_B.
pub type Rows = SVector<Real, 6>;
/// `[y | Φ]`: the residual rows and the regressor side by side.
type Regression = SMatrix<Real, 6, 5>;

/// Status bits of one payload update (0 = applied).
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PayloadStatus(pub u32);

impl PayloadStatus {
    /// The update was applied.
    pub const OK: u32 = 0;
    /// An input was refused (`PayloadEstimate::error` names it); the
    /// estimate is unchanged.
    pub const INPUT_REJECTED: u32 = 1;
    /// Pitch at ±π/2; the estimate is unchanged.
    pub const GIMBAL_LOCK: u32 = 1 << 1;
    /// A non-finite regressor, residual or innovation variance; the
    /// estimate is unchanged.
    pub const NUMERIC_FAULT: u32 = 1 << 2;
    /// No specific force; the estimate is unchanged.
    pub const NO_SPECIFIC_FORCE: u32 = 1 << 3;
    /// No rotor speeds given yet; the estimate is unchanged.
    pub const NO_ROTOR_SPEEDS: u32 = 1 << 4;
    /// The first update only primes the differences; unchanged.
    pub const PRIMING: u32 = 1 << 5;
    /// The update went to the model-error baseline
    /// (`PayloadConfig::baseline_time`); θ is unchanged.
    pub const BASELINE: u32 = 1 << 6;
    /// Every bit with its name, in bit order.
    pub const NAMES: [(u32, &'static str); 7] = [
        (Self::INPUT_REJECTED, "input_rejected"),
        (Self::GIMBAL_LOCK, "gimbal_lock"),
        (Self::NUMERIC_FAULT, "numeric_fault"),
        (Self::NO_SPECIFIC_FORCE, "no_specific_force"),
        (Self::NO_ROTOR_SPEEDS, "no_rotor_speeds"),
        (Self::PRIMING, "priming"),
        (Self::BASELINE, "baseline"),
    ];
    /// True when `bit` is set.
    pub fn has(&self, bit: u32) -> bool {
        self.0 & bit != 0
    }
    /// True when the update was applied.
    pub fn applied(&self) -> bool {
        self.0 == Self::OK
    }
}

/// The payload estimate after one update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadEstimate {
    /// `m_p`, kg.
    pub mass: Real,
    /// `c_p`, m, in Σ_j (the holding link's `com_j` frame); zero while
    /// `mass <` [`COM_MASS_FLOOR`].
    pub com: Vec3,
    /// `θ = (m_p, m_p c_p)`: kg, kg m.
    pub theta: Theta,
    /// Covariance of `θ`.
    pub covariance: Mat4,
    /// `σ(m_p)`, kg.
    pub mass_std: Real,
    /// `σ(c_p)` per component (first order in `θ`), m; zero while
    /// `mass <` [`COM_MASS_FLOOR`].
    pub com_std: Vec3,
    /// `σ(m_p) ≤ mass_std` and (below [`COM_MASS_FLOOR`] or every
    /// `σ(c_p) ≤ com_std`), held for `hold_time`.
    pub converged: bool,
    /// Time the criterion has held, s.
    pub converged_for: Real,
    /// What happened ([`PayloadStatus`] bits).
    pub status: PayloadStatus,
    /// The refused input, with `INPUT_REJECTED` or `GIMBAL_LOCK`.
    pub error: Option<InputError>,
}

/// What one update uses, all at one instant (Σ_B unless said).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadInputs<'a> {
    /// `^I R_B`.
    pub rot_nb: Mat3,
    /// `ω_b`, rad/s.
    pub omega_b: Vec3,
    /// `ω̇_b`, rad/s².
    pub omega_dot_b: Vec3,
    /// Accelerometer `f_b = Rᵀ(v̇_n − g e3)` at O, m/s².
    pub specific_force_b: Vec3,
    /// Joint angles, rates, accelerations (model length): rad, rad/s, rad/s².
    pub q: &'a [Real],
    /// See `q`.
    pub qd: &'a [Real],
    /// See `q`.
    pub qdd: &'a [Real],
    /// Rotor speeds acting, rad/s, eq22 order.
    pub rotor_speeds: [Real; MAX_ROTORS],
}

impl<'a> PayloadInputs<'a> {
    /// The inputs of one update from a measurement (the model's `n` joints),
    /// with `ω̇_b` and `q̈` as the caller has them (differenced or known)
    /// and the rotor speeds acting.
    pub(crate) fn from_measurement(
        meas: &'a Measurement,
        trig: &EulerTrig,
        omega_dot_b: Vec3,
        specific_force_b: Vec3,
        qdd: &'a JointVec,
        rotor_speeds: [Real; MAX_ROTORS],
        n: usize,
    ) -> Self {
        Self {
            rot_nb: trig.rotation(),
            omega_b: meas.omega_b,
            omega_dot_b,
            specific_force_b,
            q: joints(&meas.q, n),
            qd: joints(&meas.qd, n),
            qdd: joints(qdd, n),
            rotor_speeds,
        }
    }
}

/// `θ`, its covariance and the convergence clock; the filtered
/// differences for `ω̇_b`, `q̈`, the filtered regression's low-passes and
/// the model-error baseline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadFilter {
    cfg: PayloadConfig,
    link: usize,
    dt: Real,
    lambda: Real,
    theta: Theta,
    p: Mat4,
    held: Real,
    omega_rate: FilteredRate<Vec3>,
    qd_rate: FilteredRate<SVector<Real, MAX_LINKS>>,
    /// `[y | Φ]`: the residual rows and the regressor through one low-pass.
    regression_lp: LowPass<Regression>,
    baseline: Baseline,
    primed: bool,
}

/// The model error seen before any payload: the mean residual `ȳ` and
/// rotor wrench `w̄` over the baseline time, then the thrust scale
/// `κ = ȳ_Fz / w̄_Fz` and the constant wrench `b = ȳ − κ w̄`
/// (`docs/derivations.md#payload`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Baseline {
    samples: u32,
    mean_rows: Rows,
    mean_wrench: Rows,
    kappa: Real,
    bias: Rows,
}

/// `x̄ ← x̄ + (x − x̄)/n`, the running mean after its `n`-th sample.
#[inline(never)]
fn mean_step(mean: &mut Rows, x: &Rows, n: Real) {
    *mean += (x - *mean) / n;
}

impl Baseline {
    fn add(&mut self, y: &Rows, w: &Rows) {
        self.samples = self.samples.saturating_add(1);
        let n = self.samples as Real;
        mean_step(&mut self.mean_rows, y, n);
        mean_step(&mut self.mean_wrench, w, n);
        let wz = self.mean_wrench.z;
        self.kappa = if math::abs(wz) > Real::EPSILON {
            self.mean_rows.z / wz
        } else {
            0.0
        };
        self.bias = self.mean_rows - self.mean_wrench * self.kappa;
    }
    /// The model error's part of a residual whose rotor wrench is `w`.
    fn error(&self, w: &Rows) -> Rows {
        self.bias + w * self.kappa
    }
}

/// `x y`, or `x yᵀ` with `transpose`, each entry summed in index order
/// from its first term (nalgebra's rounding), in loops: one small body for
/// both products of [`joseph`].
#[inline(never)]
fn product(x: &Mat4, y: &Mat4, transpose: bool) -> Mat4 {
    let at = |m: &Mat4, i: usize, j: usize| m.get((i, j)).copied().unwrap_or(0.0);
    Mat4::from_fn(|i, j| {
        let yl = |l: usize| if transpose { at(y, j, l) } else { at(y, l, j) };
        (1..4).fold(at(x, i, 0) * yl(0), |s, l| s + at(x, i, l) * yl(l))
    })
}

/// The Joseph-form covariance after the scalar update of row `h` with gain
/// `k` and variance `r`: `A P Aᵀ + r k kᵀ`, `A = I − k hᵀ`, re-symmetrised
/// (the rounding of nalgebra's expression of it, entry by entry).
fn joseph(p: &Mat4, k: &SVector<Real, 4>, h: &SVector<Real, 4>, r: Real) -> Mat4 {
    let v = |x: &SVector<Real, 4>, i: usize| x.get(i).copied().unwrap_or(0.0);
    let a = Mat4::from_fn(|i, j| if i == j { 1.0 } else { 0.0 } - v(k, i) * v(h, j));
    let apa = product(&product(&a, p, false), &a, true);
    let s = |i: usize, j: usize| apa.get((i, j)).copied().unwrap_or(0.0) + v(k, i) * v(k, j) * r;
    Mat4::from_fn(|i, j| (s(i, j) + s(j, i)) * 0.5)
}

fn prior() -> Mat4 {
    let (a, b) = (
        PRIOR_MASS_STD * PRIOR_MASS_STD,
        PRIOR_MOMENT_STD * PRIOR_MOMENT_STD,
    );
    Mat4::from_diagonal(&SVector::<Real, 4>::new(a, b, b, b))
}

impl PayloadFilter {
    /// For link `link` (1-based, `None` = last) of `model`, step `dt` (s).
    pub fn new(
        model: &Model,
        dt: Real,
        link: Option<usize>,
        cfg: PayloadConfig,
    ) -> Result<Self, ConfigError> {
        validate_dt(dt)?;
        cfg.validate()?;
        let link = model
            .link_index(link)
            .map_err(|_| ConfigError::new(ConfigOption::PayloadLink, ErrorKind::BadRange))?;
        Ok(Self {
            cfg,
            link,
            dt,
            lambda: math::exp(-dt / cfg.window),
            theta: Theta::zeros(),
            p: prior(),
            held: 0.0,
            omega_rate: FilteredRate::new(cfg.rate_tau, dt, Vec3::zeros()),
            qd_rate: FilteredRate::new(cfg.rate_tau, dt, SVector::zeros()),
            regression_lp: LowPass::new(cfg.regression_tau, dt),
            baseline: Baseline::default(),
            primed: false,
        })
    }

    /// Back to the prior: no payload, prior covariance; the differences,
    /// the low-passes and the baseline start afresh.
    pub fn reset(&mut self) {
        self.theta = Theta::zeros();
        self.p = prior();
        self.held = 0.0;
        self.omega_rate.reset();
        self.qd_rate.reset();
        self.regression_lp.reset(None);
        self.baseline = Baseline::default();
        self.primed = false;
    }

    /// `ω̇_b` and `q̈` (rad/s², all joint slots) by the filtered differences
    /// of `ω_b` and `q̇` (time constant `rate_tau`); `None` at the first
    /// call after a reset (no difference yet).
    pub fn differences(&mut self, omega_b: &Vec3, qd: &JointVec) -> Option<(Vec3, JointVec)> {
        let primed = self.primed;
        self.primed = true;
        let wd = self.omega_rate.update(*omega_b);
        let qdd = self.qd_rate.update(SVector::<Real, MAX_LINKS>::from(*qd));
        primed.then_some((wd, qdd.into()))
    }

    /// True while the updates go to the model-error baseline.
    fn in_baseline(&self) -> bool {
        (self.baseline.samples as Real) * self.dt < self.cfg.baseline_time
    }
    /// The holding link, 0-based.
    pub fn link(&self) -> usize {
        self.link
    }
    /// The options.
    pub fn config(&self) -> &PayloadConfig {
        &self.cfg
    }
    /// `θ`.
    pub fn theta(&self) -> &Theta {
        &self.theta
    }

    /// The current estimate with `status` and `error`.
    pub fn estimate(&self, status: PayloadStatus, error: Option<InputError>) -> PayloadEstimate {
        let m = self.theta.x;
        let s = Vec3::new(self.theta.y, self.theta.z, self.theta.w);
        let mass_std = math::sqrt(self.p.m11.max(0.0));
        let (com, com_std) = if m >= COM_MASS_FLOOR {
            // c = s/m: ∂c/∂θ = [−s/m², 1/m].
            // J P Jᵀ by `product`, J padded with a zero fourth row (the
            // rows of J are those of nalgebra's 3×4 product, bit for bit).
            let ds = -s / (m * m);
            let jac = Mat4::from_fn(|i, q| match (i, q) {
                (3, _) => 0.0,
                (_, 0) => ds.get(i).copied().unwrap_or(0.0),
                _ => (if q == i + 1 { 1.0 } else { 0.0 }) / m,
            });
            let cov = product(&product(&jac, &self.p, false), &jac, true);
            let std = Vec3::new(cov.m11, cov.m22, cov.m33).map(|v| math::sqrt(v.max(0.0)));
            (s / m, std)
        } else {
            (Vec3::zeros(), Vec3::zeros())
        };
        PayloadEstimate {
            mass: m,
            com,
            theta: self.theta,
            covariance: self.p,
            mass_std,
            com_std,
            converged: self.held >= self.cfg.hold_time && self.criterion(mass_std, &com_std),
            converged_for: self.held,
            status,
            error,
        }
    }

    #[inline(never)]
    fn criterion(&self, mass_std: Real, com_std: &Vec3) -> bool {
        mass_std <= self.cfg.mass_std && com_std.iter().all(|v| *v <= self.cfg.com_std)
    }

    /// One update from the residual of `model` (a model that already holds
    /// the payload `applied` on the same link, zero for the nominal one:
    /// the residual is then shifted by `Φ θ_a`). A bad value leaves the
    /// filter unchanged and is reported.
    pub fn update(
        &mut self,
        model: &Model,
        kin: &mut ArmKinematics,
        applied: &Theta,
        allocator: &Allocator,
        inp: &PayloadInputs<'_>,
    ) -> PayloadEstimate {
        let fault = |s: &Self| s.estimate(PayloadStatus(PayloadStatus::NUMERIC_FAULT), None);
        if let Err(e) = kin.update(model, inp.q, inp.qd, Some(inp.qdd)) {
            return self.estimate(PayloadStatus(PayloadStatus::INPUT_REJECTED), Some(e));
        }
        let ip = InertiaParams::from_kinematics(model, kin);
        let (w, wd, f) = (&inp.omega_b, &inp.omega_dot_b, &inp.specific_force_b);
        let Some(lm) = LinkMotion::new(model, kin, self.link, w, wd, f) else {
            return fault(self);
        };
        let (f_pred, t_pred) = predicted_wrench(model, &ip, &inp.rot_nb, w, wd, f);
        let wr = allocator.wrench(&RotorVec::from(inp.rotor_speeds));
        let phi = lm.regressor();
        // Residual against the nominal model: measured − model + Φ θ_a (+ the
        // quadratic moment of θ_a), minus the quadratic moment of the prior θ.
        let shift = phi * applied;
        let mut y = SVector::<Real, 6>::zeros();
        let yf = Vec3::new(0.0, 0.0, -wr.thrust) - f_pred;
        // The pseudo-linear term at the estimate: only for a mass whose CoM
        // is reported, the CoM within PSEUDO_MAX_RADIUS (with a small or
        // wrong mass, s/m is noise and the term would feed it back).
        let (floor, radius) = (COM_MASS_FLOOR, PSEUDO_MAX_RADIUS);
        let yt = wr.torque_b - t_pred + lm.moment_quadratic(applied, floor, radius)
            - lm.moment_quadratic(&self.theta, floor, radius);
        y.fixed_rows_mut::<3>(0).copy_from(&yf);
        y.fixed_rows_mut::<3>(3).copy_from(&yt);
        y += shift;
        let mut w = Rows::zeros();
        w.z = -wr.thrust;
        w.fixed_rows_mut::<3>(3).copy_from(&wr.torque_b);
        if !all_finite(y.as_slice()) || !all_finite(phi.as_slice()) || !all_finite(w.as_slice()) {
            return fault(self);
        }
        if self.in_baseline() {
            self.baseline.add(&y, &w);
            return self.estimate(PayloadStatus(PayloadStatus::BASELINE), None);
        }
        if self.cfg.baseline_time > 0.0 {
            y -= self.baseline.error(&w);
        }
        // The same low-pass on both sides: y = Φ θ holds for the filtered
        // rows as well (θ constant), with the noise of both averaged.
        let mut yphi = Regression::zeros();
        yphi.column_mut(0).copy_from(&y);
        yphi.fixed_columns_mut::<4>(1).copy_from(&phi);
        let yphi = self.regression_lp.update(yphi);
        let rows = if self.cfg.use_moment { 6 } else { 3 };
        let (rf, rt) = (
            self.cfg.force_noise * self.cfg.force_noise,
            self.cfg.moment_noise * self.cfg.moment_noise,
        );
        // Forgetting, bounded by the prior's trace.
        let mut p = self.p / self.lambda;
        let cap = prior().trace();
        let tr = p.trace();
        if tr > cap {
            p *= cap / tr;
        }
        let mut theta = self.theta;
        for i in 0..rows {
            let h =
                SVector::<Real, 4>::from_fn(|j, _| yphi.get((i, j + 1)).copied().unwrap_or(0.0));
            let r = if i < 3 { rf } else { rt };
            let ph = p * h;
            let s = h.dot(&ph) + r;
            if !(s.is_finite() && s > 0.0) {
                return fault(self);
            }
            let k = ph / s;
            let innov = yphi.get((i, 0)).copied().unwrap_or(0.0) - h.dot(&theta);
            theta += k * innov;
            p = joseph(&p, &k, &h, r);
        }
        if !all_finite(theta.as_slice()) || !all_finite(p.as_slice()) {
            return fault(self);
        }
        self.theta = theta;
        self.p = p;
        let est = self.estimate(PayloadStatus::default(), None);
        if self.criterion(est.mass_std, &est.com_std) {
            self.held += self.dt;
        } else {
            self.held = 0.0;
        }
        self.estimate(PayloadStatus::default(), None)
    }
}

/// A payload estimator on its own: the filter, a model (the nominal one)
/// and filtered differences for `ω̇_b` and `q̈`.
#[derive(Debug, Clone, Copy)]
pub struct PayloadEstimator {
    model: Model,
    allocator: Allocator,
    filter: PayloadFilter,
    rotor_speeds: Option<[Real; MAX_ROTORS]>,
}

impl PayloadEstimator {
    /// For `model` (nominal: without the payload), step `dt` (s), link
    /// `link` (1-based, `None` = last) and options.
    pub fn new(
        model: &Model,
        dt: Real,
        link: Option<usize>,
        cfg: PayloadConfig,
    ) -> Result<Self, ConfigError> {
        let filter = PayloadFilter::new(model, dt, link, cfg)?;
        Ok(Self {
            model: *model,
            allocator: Allocator::new(model.rotors()),
            filter,
            rotor_speeds: None,
        })
    }

    /// The filter (θ, covariance, options).
    pub fn filter(&self) -> &PayloadFilter {
        &self.filter
    }
    /// The nominal model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// Back to the prior; the differences start afresh.
    pub fn reset(&mut self) {
        self.filter.reset();
        self.rotor_speeds = None;
    }

    /// One update. `meas.specific_force_b` is required; without
    /// `meas.rotor_speeds` the last ones given are used; without `meas.qdd`
    /// `q̈` is the filtered difference of `q̇`, and `ω̇_b` always is that of
    /// `ω_b`. A refused input, a pitch of ±π/2 or a numeric fault leaves
    /// the estimate unchanged (and the differences unprimed for that
    /// sample) and is reported in the status.
    pub fn update(&mut self, meas: &Measurement) -> PayloadEstimate {
        let n = self.model.n_links();
        let flag =
            |s: &Self, bit: u32, e: Option<InputError>| s.filter.estimate(PayloadStatus(bit), e);
        if let Err(e) = meas.check(n) {
            return flag(self, PayloadStatus::INPUT_REJECTED, Some(e));
        }
        let trig = EulerTrig::new(&meas.euler);
        if let Err(e) = trig.euler_rate_matrix() {
            return flag(self, PayloadStatus::GIMBAL_LOCK, Some(e));
        }
        let Some(f) = meas.specific_force_b else {
            return flag(self, PayloadStatus::NO_SPECIFIC_FORCE, None);
        };
        if meas.rotor_speeds.is_some() {
            self.rotor_speeds = meas.rotor_speeds;
        }
        let Some((wd, qdd_diff)) = self.filter.differences(&meas.omega_b, &meas.qd) else {
            return flag(self, PayloadStatus::PRIMING, None);
        };
        let Some(speeds) = self.rotor_speeds else {
            return flag(self, PayloadStatus::NO_ROTOR_SPEEDS, None);
        };
        let qdd = meas.qdd.unwrap_or(qdd_diff);
        let inp = PayloadInputs::from_measurement(meas, &trig, wd, f, &qdd, speeds, n);
        let mut kin = ArmKinematics::default();
        let est = self.filter.update(
            &self.model,
            &mut kin,
            &Theta::zeros(),
            &self.allocator,
            &inp,
        );
        if est.status.has(PayloadStatus::NUMERIC_FAULT) {
            return est;
        }
        if !all_finite(est.theta.as_slice()) {
            self.filter.reset();
            return flag(self, PayloadStatus::NUMERIC_FAULT, None);
        }
        est
    }
}

#[cfg(test)]
mod tests;

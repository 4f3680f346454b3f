//! Options of the payload estimator ([`PayloadConfig`]) and of applying its
//! estimates in the controller ([`PayloadLimits`]), with their validation
//! (`docs/derivations.md#payload`).

use crate::error::{ConfigError, ConfigOption, ErrorKind};
use crate::Real;

/// Default [`PayloadConfig::regression_tau`], s.
pub const REGRESSION_TAU: Real = 0.05;

/// Options of the payload estimator, validated by
/// [`PayloadConfig::validate`].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadConfig {
    /// Forgetting time constant, s, > 0: per step the information is
    /// multiplied by `λ = exp(−dt/window)`.
    pub window: Real,
    /// Standard deviation of a force row (N) per sample, > 0.
    pub force_noise: Real,
    /// Standard deviation of a moment row (N m) per sample, > 0.
    pub moment_noise: Real,
    /// Use the moment equation (gravity moment observes the CoM's
    /// horizontal projection at hover); `false` = force rows only.
    pub use_moment: bool,
    /// Time constant of the filtered differences giving `ω̇_b` and `q̈`
    /// (from the gyro and `q̇`; a known `q̈` is used as it is), s, ≥ 0
    /// (0 = backward differences).
    pub rate_tau: Real,
    /// Convergence: `σ(m_p)` at most this, kg, > 0.
    pub mass_std: Real,
    /// Convergence: every `σ(c_p)` component at most this, m, > 0.
    pub com_std: Real,
    /// Convergence: both criteria held for this long, s, ≥ 0.
    pub hold_time: Real,
    /// Filtered regression, s, ≥ 0: the residual and every regressor column
    /// go through the same first-order low-pass of this time constant before
    /// the update (0 = the rows as they are; `docs/derivations.md#payload`).
    pub regression_tau: Real,
    /// Model-error baseline, s, ≥ 0 (0 = none): for this long after the
    /// start (or a reset) there is no payload; the mean residual is then
    /// kept as the model's error (a thrust scale and a constant wrench) and
    /// taken off every later residual (`docs/derivations.md#payload`).
    pub baseline_time: Real,
}

impl Default for PayloadConfig {
    /// Window 2 s, force 0.5 N, moment 0.05 N m, moment rows on, backward
    /// differences, converged at σ(m) ≤ 5 g and σ(c) ≤ 5 mm held 0.5 s.
    fn default() -> Self {
        Self {
            window: 2.0,
            force_noise: 0.5,
            moment_noise: 0.05,
            use_moment: true,
            rate_tau: 0.0,
            mass_std: 0.005,
            com_std: 0.005,
            hold_time: 0.5,
            regression_tau: REGRESSION_TAU,
            baseline_time: 0.0,
        }
    }
}

impl PayloadConfig {
    /// Every option finite; `window`, the noises, `mass_std`, `com_std` > 0;
    /// `rate_tau`, `hold_time` ≥ 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (option, v, strict) in [
            (ConfigOption::PayloadWindow, self.window, true),
            (ConfigOption::PayloadForceNoise, self.force_noise, true),
            (ConfigOption::PayloadMomentNoise, self.moment_noise, true),
            (ConfigOption::PayloadRateTau, self.rate_tau, false),
            (ConfigOption::PayloadMassStd, self.mass_std, true),
            (ConfigOption::PayloadComStd, self.com_std, true),
            (ConfigOption::PayloadHoldTime, self.hold_time, false),
            (
                ConfigOption::PayloadRegressionTau,
                self.regression_tau,
                false,
            ),
            (ConfigOption::PayloadBaselineTime, self.baseline_time, false),
        ] {
            if !v.is_finite() {
                return Err(ConfigError::new(option, ErrorKind::NonFinite));
            }
            if v < 0.0 || (strict && v == 0.0) {
                return Err(ConfigError::new(option, ErrorKind::NotPositive));
            }
        }
        Ok(())
    }
}

/// How the controller applies converged estimates
/// (`ControllerConfig::identify_payload`): the applied `θ` moves toward the
/// estimate along a straight line in `θ` (so the CoM of a new payload is
/// the estimate's from the start) at most `mass_rate` in `m_p` and
/// `moment_rate` in each component of `m_p c_p`; an estimate outside the
/// bounds is refused (`ControlStatus::PAYLOAD_REJECTED`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadLimits {
    /// Largest rate of change of the applied `m_p`, kg/s, > 0.
    pub mass_rate: Real,
    /// Largest rate of change of each component of the applied
    /// `m_p c_p`, kg m/s, > 0.
    pub moment_rate: Real,
    /// Largest `m_p` accepted, as a fraction of the nominal `m_s`, > 0.
    pub max_mass_fraction: Real,
    /// Largest `|c_p|` accepted (distance from the link frame's origin), m,
    /// positive. A mass below `−mass_std` (significantly negative) is
    /// refused too.
    pub max_radius: Real,
    /// Dead band, kg, ≥ 0: an accepted estimate below it is applied as no
    /// payload (the nominal model), so that the estimator's error with no
    /// payload never reaches the model.
    pub min_mass: Real,
}

impl Default for PayloadLimits {
    /// 0.2 kg/s, 0.02 kg m/s, half the vehicle's mass, 0.5 m, 0.02 kg.
    fn default() -> Self {
        Self {
            mass_rate: 0.2,
            moment_rate: 0.02,
            max_mass_fraction: 0.5,
            max_radius: 0.5,
            min_mass: 0.02,
        }
    }
}

impl PayloadLimits {
    /// Every limit finite and > 0 (`min_mass` ≥ 0).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !self.min_mass.is_finite() {
            return Err(ConfigError::new(
                ConfigOption::PayloadMinMass,
                ErrorKind::NonFinite,
            ));
        }
        if self.min_mass < 0.0 {
            return Err(ConfigError::new(
                ConfigOption::PayloadMinMass,
                ErrorKind::NotPositive,
            ));
        }
        for (option, v) in [
            (ConfigOption::PayloadMassRate, self.mass_rate),
            (ConfigOption::PayloadMomentRate, self.moment_rate),
            (ConfigOption::PayloadMaxMassFraction, self.max_mass_fraction),
            (ConfigOption::PayloadMaxRadius, self.max_radius),
        ] {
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

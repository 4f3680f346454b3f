//! The options of the controller ([`ControllerConfig`]) and their one
//! validation.

use super::integral::TILT_INTEGRAL_SCALE;
use super::MAX_DELAY_STEPS;
use crate::disturbance::TauForm;
use crate::error::{ConfigError, ConfigOption, ErrorKind};
use crate::estimator::EstimatorNoise;
use crate::model::Model;
use crate::payload::{PayloadConfig, PayloadLimits};
use crate::validate::validate_dt;
use crate::Real;

/// Controller options, validated by [`super::Controller::new`].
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
    /// rotated to NED. [`Self::default`] says false; [`Self::for_model`]
    /// says true when the model's rotors lag (docs/reality.md#default).
    pub reject_unmodelled: bool,
    /// With `reject_unmodelled`, the fraction of `τ_u` cancelled, in
    /// [0, 1]. `τ_u` comes from the measured `ω̇` of the last steps, so its
    /// cancellation closes a loop through the measurement latency: in full
    /// it takes the whole controller's delay margin from about 72 to about
    /// 61 ms at 50 ms rotors (docs/reality.md#delay-margin).
    /// [`Self::default`] says 1; [`Self::for_model`] says
    /// [`DEFAULT_UNMODELLED_TORQUE_FRACTION`] when the rotors lag.
    pub unmodelled_torque_fraction: Real,
    /// eq21 or the exact form for `τ̂_dis`.
    pub form: TauForm,
    /// With `compensate`, also cancel the terms of `F̂_dis`, `τ̂_dis` in the
    /// UAV's estimated angular acceleration, `-m_s R (ω̇_b × r_oc)` and
    /// `-I_man ω̇_b` (eq20, eq21). False leaves them to the attitude loop:
    /// with lagged rotors and latency the estimate of `ω̇_b` is late, and
    /// cancelling it closes a loop that oscillates near the roll/pitch
    /// crossover (docs/reality.md#tried). [`Self::default`] says true (the
    /// paper); [`Self::for_model`] follows the model's rotors.
    ///
    /// False also changes eq28's inertia: `ν2` is multiplied by the whole
    /// vehicle's inertia about its centre of mass,
    /// `I_C = I_b + I_man − m_s (|r_oc|² 1 − r_oc r_ocᵀ)` (Σ_B, kg m², at
    /// this step's arm pose), instead of the UAV's `I_b`: the arm's
    /// reaction is then cancelled through the commanded `ν2`, not through
    /// a late `ω̇_b` estimate (`docs/derivations.md#whole-inertia`).
    pub compensate_angular_acceleration: bool,
    /// Rotor-lag lead ([`crate::rotor::RotorLead`],
    /// `docs/derivations.md#lead`), s, ≥ 0: the command is shaped so that
    /// the model's rotors deliver the allocated speeds through a lag of
    /// this time constant instead of `rotors.time_constant`; 0 (or ≥ the
    /// model's time constant) = off. [`Self::default`] says 0;
    /// [`Self::for_model`] says [`DEFAULT_ROTOR_LEAD_TAU`] when the
    /// model's rotors are slower than that.
    pub rotor_lead_tau: Real,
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
    /// estimator's model is then fed the rotor speeds predicted for the
    /// step the measurement was taken in, not the latest ones.
    pub delay_steps: u32,
    /// Time constant of the low-pass on `v̇_b` used for `Φ̇_d`, s: `v̇` of O
    /// responds at once to the torque (through `ω̇ × r_oc`), so an unfiltered
    /// feed-forward closes a one-step loop through the attitude reference.
    pub accel_tau: Real,
    /// Integral action on `x, y, z, ψ` ([`super::integral`]), relative to each
    /// axis' PD gains of `K`: `k_I = integral_gain · k_p k_d` (1/s³), in
    /// [0, 1) (1 is the Routh bound of eq30's double integrator). 0 = no
    /// integral (eq32 as printed). Default 0.2: for the default design of
    /// the paper platform the slowest pole of a position axis moves from
    /// −2.54 to −1.57 /s (docs/derivations.md#integral).
    pub integral_gain: Real,
    /// Largest integral contribution per axis, m/s² for `x, y, z` (NED),
    /// rad/s² for `ψ`, ≥ 0 (0 = no integral). Default 2.0 (0.2 g: a 20 %
    /// thrust error).
    pub integral_limit: Real,
    /// Integral action on roll and pitch too ([`super::integral`]): the
    /// attitude rows' `k_I = integral_gain · k_p k_d`, clamped to
    /// `integral_limit` (rad/s²), added to `ν2`. A static torque error (the
    /// arm's gravity torque compensated through rotors whose thrust
    /// coefficient is off, a CoM error) is then removed inside the attitude
    /// loop; without it the vehicle tilts and only the slow position
    /// integral pulls it back (`docs/derivations.md#tilt-integral`).
    /// [`Self::default`] says false (the paper); [`Self::for_model`] says
    /// true when the model's rotors lag.
    pub tilt_integral: bool,
    /// Identify a payload inside the step ([`crate::payload`],
    /// `docs/derivations.md#payload`; needs the specific force) and fly
    /// with its converged estimates, applied within `payload_limits`.
    /// Default off (the step is then what it was without it).
    pub identify_payload: bool,
    /// The link holding the payload, 1-based; 0 = the last.
    pub payload_link: u32,
    /// The payload estimator's options.
    pub payload: PayloadConfig,
    /// Rates and bounds of applying its estimates.
    pub payload_limits: PayloadLimits,
}

/// The rotor-lag lead of [`ControllerConfig::for_model`], s: the effective
/// actuator lag at which the default design of the paper platform keeps
/// ≥ 45° and ≥ 10 ms on the whole tilt loop (docs/margins.md).
pub const DEFAULT_ROTOR_LEAD_TAU: Real = 0.02;

/// The cancelled fraction of the unmodelled torque of
/// [`ControllerConfig::for_model`] with lagged rotors: the largest in steps
/// of 0.1 with which the whole controller in MuJoCo still decays at 0.9 ×
/// the whole tilt loop's delay margin (64 ms of extra latency at 50 ms
/// rotors; docs/reality.md#delay-margin).
pub const DEFAULT_UNMODELLED_TORQUE_FRACTION: Real = 0.7;

impl ControllerConfig {
    /// The defaults for `model`, the one rule every front end uses: as
    /// [`Self::default`], but `compensate_angular_acceleration` only when
    /// the rotors do not lag (`rotors.time_constant == 0`, the paper's
    /// plant; with a lag the late `ω̇_b` estimate is left to the attitude
    /// loop, docs/reality.md#tried), the rotor lead
    /// [`DEFAULT_ROTOR_LEAD_TAU`] when the rotors are slower than it, and,
    /// when they lag, the tilt integral (`tilt_integral`) and the
    /// unmodelled-wrench observer (`reject_unmodelled`) with
    /// [`DEFAULT_UNMODELLED_TORQUE_FRACTION`] of its torque
    /// (docs/reality.md#default).
    pub fn for_model(model: &Model) -> Self {
        let tau = model.rotors().time_constant;
        let lagged = tau > 0.0;
        Self {
            compensate_angular_acceleration: !lagged,
            reject_unmodelled: lagged,
            unmodelled_torque_fraction: if lagged {
                DEFAULT_UNMODELLED_TORQUE_FRACTION
            } else {
                1.0
            },
            tilt_integral: lagged,
            rotor_lead_tau: if tau > DEFAULT_ROTOR_LEAD_TAU {
                DEFAULT_ROTOR_LEAD_TAU
            } else {
                0.0
            },
            ..Self::default()
        }
    }

    /// The tilt integral's gain relative to `k_p k_d` of the attitude rows
    /// ([`super::integral`], `docs/derivations.md#tilt-integral`):
    /// `TILT_INTEGRAL_SCALE · integral_gain` when `tilt_integral` is on and
    /// `integral_limit` > 0, else 0 (no tilt integral). The one rule the
    /// controller and the whole tilt loop's margins take.
    pub fn tilt_integral_ratio(&self) -> Real {
        if self.tilt_integral && self.integral_limit > 0.0 {
            TILT_INTEGRAL_SCALE * self.integral_gain
        } else {
            0.0
        }
    }

    /// True when eq28 multiplies `ν2` by the whole vehicle's inertia `I_C`
    /// (without the `ω̇_b` terms), false for the UAV's `I_b`: the one rule
    /// (`docs/derivations.md#whole-inertia`).
    pub fn whole_inertia(&self) -> bool {
        !self.compensate_angular_acceleration
    }

    /// Check every option once; the error names the option. `max_tilt` in
    /// (0, 1.5) rad, `max_position_error` > 0, `derivative_tau` and
    /// `accel_tau` and `rotor_lead_tau` ≥ 0, `delay_steps` ≤ [`MAX_DELAY_STEPS`], `dt` in (0, 1]
    /// s, `integral_gain` in [0, 1), `integral_limit` ≥ 0,
    /// `unmodelled_torque_fraction` in [0, 1], every noise
    /// figure > 0, the payload options as [`PayloadConfig::validate`] and
    /// [`PayloadLimits::validate`] (`payload_link` by `Controller::new`);
    /// all finite.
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
            (ConfigOption::RotorLeadTau, self.rotor_lead_tau),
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
        // In [0, hi), or [0, hi] where `hi` itself is allowed.
        for (option, v, hi, hi_allowed) in [
            (ConfigOption::IntegralGain, self.integral_gain, 1.0, false),
            (
                ConfigOption::IntegralLimit,
                self.integral_limit,
                Real::MAX,
                false,
            ),
            (
                ConfigOption::UnmodelledTorqueFraction,
                self.unmodelled_torque_fraction,
                1.0,
                true,
            ),
        ] {
            if !v.is_finite() {
                return bad(option, ErrorKind::NonFinite);
            }
            if !(v >= 0.0 && (v < hi || (hi_allowed && v == hi))) {
                return bad(option, ErrorKind::BadRange);
            }
        }
        self.payload.validate()?;
        self.payload_limits.validate()?;
        self.noise.validate()
    }
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            compensate: true,
            reject_unmodelled: false,
            unmodelled_torque_fraction: 1.0,
            delay_steps: 0,
            form: TauForm::Paper,
            compensate_angular_acceleration: true,
            rotor_lead_tau: 0.0,
            noise: EstimatorNoise::default(),
            max_tilt: 0.6,
            max_position_error: 1.0,
            derivative_tau: 0.05,
            accel_tau: 0.02,
            integral_gain: 0.2,
            integral_limit: 2.0,
            tilt_integral: false,
            identify_payload: false,
            payload_link: 0,
            payload: PayloadConfig::default(),
            payload_limits: PayloadLimits::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ControllerConfig;
    use crate::fixtures::paper_model;
    use crate::{Model, RotorParams};

    fn lagged(time_constant: crate::Real) -> Option<Model> {
        let m = paper_model();
        let rotors = RotorParams {
            time_constant,
            ..*m.rotors()
        };
        let (base_p, base_r) = (*m.base_position_b(), *m.base_rotation_b());
        Model::new(m.gravity(), *m.uav(), rotors, base_p, base_r, m.links()).ok()
    }

    #[test]
    fn the_model_defaults_change_only_with_lag() {
        // τ = 0: the paper's defaults, field for field.
        assert_eq!(
            ControllerConfig::for_model(&paper_model()),
            ControllerConfig::default()
        );
        let with_lag = lagged(0.05).map(|m| ControllerConfig::for_model(&m));
        assert_eq!(
            with_lag,
            Some(ControllerConfig {
                compensate_angular_acceleration: false,
                rotor_lead_tau: 0.02,
                reject_unmodelled: true,
                unmodelled_torque_fraction: 0.7,
                tilt_integral: true,
                ..ControllerConfig::default()
            })
        );
        // Rotors as fast as the lead or faster: no lead.
        let fast = lagged(0.02).map(|m| ControllerConfig::for_model(&m));
        assert_eq!(fast.map(|c| c.rotor_lead_tau), Some(0.0));
        assert_eq!(fast.map(|c| c.tilt_integral), Some(true));
    }

    /// The tilt integral acts with `2 · integral_gain` of the attitude rows'
    /// `k_p k_d` (docs/derivations.md#tilt-integral) only when it is on and
    /// the integrals have a limit.
    #[test]
    fn the_tilt_integral_ratio_follows_its_switch_and_the_limit() {
        let on = ControllerConfig {
            tilt_integral: true,
            ..ControllerConfig::default()
        };
        assert_eq!(on.tilt_integral_ratio(), 2.0 * on.integral_gain);
        assert_eq!(ControllerConfig::default().tilt_integral_ratio(), 0.0);
        for c in [
            ControllerConfig {
                integral_limit: 0.0,
                ..on
            },
            ControllerConfig {
                integral_gain: 0.0,
                ..on
            },
        ] {
            assert_eq!(c.tilt_integral_ratio(), 0.0);
        }
    }

    #[test]
    fn an_unmodelled_torque_fraction_outside_0_1_is_refused() {
        use crate::error::{ConfigError, ConfigOption, ErrorKind};
        for (v, kind) in [
            (-0.01, Some(ErrorKind::BadRange)),
            (1.01, Some(ErrorKind::BadRange)),
            (crate::Real::NAN, Some(ErrorKind::NonFinite)),
            (0.0, None),
            (1.0, None),
        ] {
            let c = ControllerConfig {
                unmodelled_torque_fraction: v,
                ..ControllerConfig::default()
            };
            let want = kind.map_or(Ok(()), |k| {
                Err(ConfigError::new(ConfigOption::UnmodelledTorqueFraction, k))
            });
            assert_eq!(c.validate(), want, "{v}");
        }
    }

    #[test]
    fn a_negative_or_non_finite_lead_is_refused() {
        use crate::error::{ConfigError, ConfigOption, ErrorKind};
        for (v, kind) in [
            (-0.01, ErrorKind::BadRange),
            (crate::Real::NAN, ErrorKind::NonFinite),
        ] {
            let c = ControllerConfig {
                rotor_lead_tau: v,
                ..ControllerConfig::default()
            };
            assert_eq!(
                c.validate(),
                Err(ConfigError::new(ConfigOption::RotorLeadTau, kind))
            );
        }
    }
}

//! The noise model of the disturbance estimator and its validation.

use crate::error::{ConfigError, ConfigOption, ErrorKind};
use crate::Real;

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

//! Error values of the core. All are `#[repr(C)]` plain data so that the C ABI
//! can hand them over unchanged.

/// Which model parameter an error is about.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// `g`, m/s².
    Gravity = 1,
    /// `m_b`, kg.
    UavMass,
    /// `I_b`, kg m².
    UavInertia,
    /// Rotor distance `d`, m.
    RotorArmLength,
    /// `c_T`, N/(rad/s)².
    RotorThrustCoeff,
    /// `c_τ`, N m/(rad/s)².
    RotorTorqueCoeff,
    /// Lowest rotor speed, rad/s.
    RotorMinSpeed,
    /// Highest rotor speed, rad/s.
    RotorMaxSpeed,
    /// `^B o_0`, m.
    ArmBasePosition,
    /// `^B R_0`.
    ArmBaseRotation,
    /// The list of links.
    ArmLinks,
    /// A link's DH row.
    LinkDh,
    /// A link's mass, kg.
    LinkMass,
    /// A link's CoM `^j p_cj`, m.
    LinkCom,
    /// A link's inertia `I_j^{cj}`, kg m².
    LinkInertia,
    /// The rotation of a link's placement.
    LinkPlacementRotation,
    /// The translation of a link's placement, m.
    LinkPlacementTranslation,
    /// Rotor speed time constant, s (≥ 0).
    RotorTimeConstant,
    /// Rotor slew-rate limit, rad/s² (> 0, +∞ = none).
    RotorSlewRate,
    /// The number of rotors of a geometry (4..=`MAX_ROTORS`).
    RotorCount,
    /// A rotor's position in Σ_B, m (`link` = the rotor index).
    RotorPosition,
    /// A rotor's thrust axis in Σ_B, unit (`link` = the rotor index).
    RotorAxis,
    /// A rotor's spin, ±1 (`link` = the rotor index).
    RotorSpin,
}

/// What is wrong with a parameter or an input.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// NaN or infinite.
    NonFinite = 1,
    /// Must be strictly positive.
    NotPositive,
    /// Matrix must be symmetric.
    NotSymmetric,
    /// Matrix must be positive definite (principal moments must also obey the
    /// triangle inequality for a physical inertia).
    NotPositiveDefinite,
    /// Matrix must be a proper rotation (orthonormal, det +1).
    NotRotation,
    /// Count outside `1..=MAX_LINKS` (links) or `4..=MAX_ROTORS` (rotors).
    BadCount,
    /// Slice length does not match the model.
    WrongLength,
    /// For an input: outside its allowed range (`|x| ≤ INPUT_LIMIT`, `dt`
    /// in (0, 1] s, options as documented). For a model: a range whose
    /// upper end is not above its lower end.
    BadRange,
    /// Pitch at ±π/2, where T(Φ) is singular.
    GimbalLock,
    /// Must be a unit vector (a rotor axis) or ±1 (a spin).
    NotUnit,
}

/// A refused model parameter; `link` is the 0-based link index (the rotor
/// index for a rotor's field) or -1.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelError {
    /// The parameter.
    pub field: Field,
    /// What is wrong with it.
    pub kind: ErrorKind,
    /// The 0-based link index, or -1 when not about a link.
    pub link: i32,
}

impl ModelError {
    pub(crate) const fn new(field: Field, kind: ErrorKind) -> Self {
        Self {
            field,
            kind,
            link: -1,
        }
    }
    pub(crate) const fn link(field: Field, kind: ErrorKind, link: usize) -> Self {
        Self {
            field,
            kind,
            link: link as i32,
        }
    }
}

/// Which input of a step an error is about.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// Joint angles `q`, rad.
    Q = 1,
    /// Joint rates `q̇`, rad/s.
    Qd,
    /// Joint accelerations `q̈`, rad/s².
    Qdd,
    /// Euler angles `Φ`, rad.
    Euler,
    /// Body rate `ω_b`, rad/s.
    BodyRate,
    /// Body angular acceleration `ω̇_b`, rad/s² (not produced by the core
    /// at present, which estimates it; kept for the C ABI's numbering).
    BodyRateDot,
    /// Linear acceleration `v̇_b`, m/s² (as [`Input::BodyRateDot`]).
    VDot,
    /// Position `p_n`, m.
    Position,
    /// Velocity `v_n`, m/s.
    Velocity,
    /// Accelerometer specific force `f_b`, m/s².
    SpecificForce,
    /// Rotor speeds, rad/s.
    RotorSpeeds,
    /// The set point.
    Setpoint,
    /// Not produced by the core any more (options are [`ConfigError`]s);
    /// kept so that the numbering of the C ABI stays.
    Dt,
    /// Not produced by the core any more, as [`Input::Dt`].
    Noise,
    /// The filter state itself (a numeric fault; the filter was reset).
    State,
}

/// A refused step input.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputError {
    /// The input.
    pub input: Input,
    /// What is wrong with it.
    pub kind: ErrorKind,
}

impl InputError {
    pub(crate) const fn new(input: Input, kind: ErrorKind) -> Self {
        Self { input, kind }
    }
}

/// Which option of a controller or an estimator an error is about (the
/// names are those of [`crate::control::ControllerConfig`] and
/// [`crate::estimator::EstimatorNoise`]; every front end reports them by
/// these names).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigOption {
    /// The loop step `dt`, s.
    Dt = 1,
    /// The gain matrix `K` of eq32.
    Gains,
    /// `max_tilt`, rad.
    MaxTilt,
    /// `max_position_error`, m.
    MaxPositionError,
    /// `derivative_tau`, s.
    DerivativeTau,
    /// `accel_tau`, s.
    AccelTau,
    /// `delay_steps`.
    DelaySteps,
    /// `noise.gyro`.
    NoiseGyro,
    /// `noise.accel`.
    NoiseAccel,
    /// `noise.position`.
    NoisePosition,
    /// `noise.velocity`.
    NoiseVelocity,
    /// `noise.encoder`.
    NoiseEncoder,
    /// `noise.joint_rate`.
    NoiseJointRate,
    /// `noise.model_omega_dot`.
    NoiseModelOmegaDot,
    /// `noise.model_v_dot`.
    NoiseModelVDot,
    /// `noise.jerk_angular`.
    NoiseJerkAngular,
    /// `noise.jerk_linear`.
    NoiseJerkLinear,
    /// `noise.jerk_joint`.
    NoiseJerkJoint,
    /// `noise.bias_angular`.
    NoiseBiasAngular,
    /// `noise.bias_linear`.
    NoiseBiasLinear,
    /// `integral_gain`.
    IntegralGain,
    /// `integral_limit`, m/s² (rad/s² for yaw).
    IntegralLimit,
    /// `payload.window`, s (payload estimator).
    PayloadWindow,
    /// `payload.force_noise`, N.
    PayloadForceNoise,
    /// `payload.moment_noise`, N m.
    PayloadMomentNoise,
    /// `payload.rate_tau`, s.
    PayloadRateTau,
    /// `payload.mass_std`, kg.
    PayloadMassStd,
    /// `payload.com_std`, m.
    PayloadComStd,
    /// `payload.hold_time`, s.
    PayloadHoldTime,
    /// `link`: the payload's link, 1-based.
    PayloadLink,
    /// `payload.mass_rate`, kg/s.
    PayloadMassRate,
    /// `payload.moment_rate`, kg m/s.
    PayloadMomentRate,
    /// `payload.max_mass_fraction` (of the vehicle's mass).
    PayloadMaxMassFraction,
    /// `payload.max_radius`, m.
    PayloadMaxRadius,
    /// `payload.min_mass`, kg.
    PayloadMinMass,
    /// `payload.regression_tau`, s.
    PayloadRegressionTau,
    /// `payload.baseline_time`, s.
    PayloadBaselineTime,
    /// `rotor_lead_tau`, s.
    RotorLeadTau,
    /// `unmodelled_torque_fraction`.
    UnmodelledTorqueFraction,
}

/// A refused option of a controller or an estimator.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConfigError {
    /// The option.
    pub option: ConfigOption,
    /// What is wrong with it.
    pub kind: ErrorKind,
}

impl ConfigError {
    /// An error about `option`.
    pub const fn new(option: ConfigOption, kind: ErrorKind) -> Self {
        Self { option, kind }
    }
}

//! Run N estimate-and-control steps (or one stage of them) in a Rust loop.
//!
//! ```text
//! step_loop [--arm paper|seven] [--stage step|kinematics_inertia|kin_inertia_disturbance]
//!           [--steps N] [--batches B] [--warmup W] [--integral on|off]
//!           [--time-constant S]
//! step_loop --arm seven --print-model      # the arm's model in the TOML schema
//! step_loop --arm paper --print-sequence   # the 1000 measurements, one per line
//! ```
//! `--print-sequence` lines: position(3) velocity(3) euler(3) body_rate(3)
//! q(n) qd(n) specific_force(3) as Rust's shortest round-trip floats; the
//! setpoint is position (0, 0, −1), yaw 0.1.
//! Prints one `key=value` line: the median and minimum time per call over
//! `B` batches of `N` calls (wall clock), the size of the controller state
//! and a checksum of the results. The inputs (1000 distinct measurements,
//! cycled) are built before the loop, so under `valgrind --tool=callgrind`
//! the difference of the instruction counts of two runs with different `N`
//! (and `--batches 1`) is the cost of the calls alone: `benches/compare.py`
//! does that. The controller has the default options (integral action on)
//! unless `--integral off` (eq32 as printed: the checksum of the loop before
//! integral action); `--time-constant S` gives the model rotors with that
//! time constant (s, default 0 = ideal). Both are stated in the output line.
//!
//! `--warmup W` (default 0) first runs `W` steps of the sequence, untimed and
//! left out of the checksum, so that the batches time the nominal step: the
//! estimator's Kalman banks freeze at their covariance fixed point after
//! 850-1650 steps (`aerman_core::kalman`), and a step before that costs
//! more. With `W` a multiple of 1000 the batches see the same measurements
//! as without it; the checksum is then that of the steps `W + 1 ..`, not
//! the documented one of `--warmup 0` (the default, which keeps it). Under
//! callgrind the warm-up cancels in the difference of two runs.

use aerman_benches::{pd_gains, sequence, setpoint, Arm};
use aerman_core::arm::ArmKinematics;
use aerman_core::control::{Controller, ControllerConfig};
use aerman_core::disturbance::{BodyMotion, Disturbance, TauForm};
use aerman_core::estimator::Measurement;
use aerman_core::inertia::InertiaParams;
use aerman_core::rotation::EulerTrig;
use aerman_core::{Model, Vec3, MAX_LINKS};
use std::hint::black_box;
use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Stage {
    Step,
    KinematicsInertia,
    KinInertiaDisturbance,
}

impl Stage {
    fn name(self) -> &'static str {
        match self {
            Stage::Step => "step",
            Stage::KinematicsInertia => "kinematics_inertia",
            Stage::KinInertiaDisturbance => "kin_inertia_disturbance",
        }
    }
}

struct Args {
    arm: Arm,
    stage: Stage,
    steps: usize,
    batches: usize,
    warmup: usize,
    print_model: bool,
    print_sequence: bool,
    integral: bool,
    time_constant: f64,
}

/// The timed loop of the whole step (`Controller::step_ref`: the output
/// read in place, not copied): `steps` calls, cycling through `seq`.
#[inline(never)]
fn run_steps(c: &mut Controller, seq: &[Measurement], steps: usize) -> f64 {
    let sp = setpoint();
    let mut sum = 0.0;
    for m in seq.iter().cycle().take(steps) {
        let out = c.step_ref(black_box(m), black_box(&sp));
        sum += black_box(out.rotor_speeds).iter().sum::<f64>();
    }
    sum
}

/// Joint accelerations used by the model stages (what a planner would give).
fn qdd_of(m: &Measurement) -> [f64; MAX_LINKS] {
    m.qd.map(|v| -2.0 * v)
}

/// The timed loop of kinematics + inertia (and optionally eq20/eq21).
#[inline(never)]
fn run_model(model: &Model, seq: &[Measurement], steps: usize, disturbance: bool) -> f64 {
    let n = model.n_links();
    let mut kin = ArmKinematics::default();
    let mut sum = 0.0;
    for m in seq.iter().cycle().take(steps) {
        let m = black_box(m);
        let qdd = qdd_of(m);
        let (q, qd, a) = (m.q.get(..n), m.qd.get(..n), qdd.get(..n));
        let (Some(q), Some(qd), Some(a)) = (q, qd, a) else {
            continue;
        };
        if kin.update(model, q, qd, Some(a)).is_err() {
            continue;
        }
        let ip = InertiaParams::from_kinematics(model, &kin);
        sum += ip.r_oc_b.x + ip.i_man_b.trace();
        if disturbance {
            let motion = BodyMotion {
                rot_nb: EulerTrig::new(&m.euler).rotation(),
                omega_b: m.omega_b,
                omega_dot_b: Vec3::new(0.1, -0.2, 0.05),
                v_dot_n: Vec3::new(0.0, 0.1, -0.1),
            };
            let d = Disturbance::compute(model, &ip, &motion, TauForm::Paper);
            sum += d.tau_dis_b.x + d.f_dis_n.z;
        }
        black_box(&ip);
    }
    sum
}

/// `m` with its rotors' time constant set to `tc` (s), validated.
fn with_time_constant(m: &Model, tc: f64) -> Result<Model, aerman_core::ModelError> {
    let rotors = aerman_core::RotorParams {
        time_constant: tc,
        ..*m.rotors()
    };
    Model::new(
        m.gravity(),
        *m.uav(),
        rotors,
        *m.base_position_b(),
        *m.base_rotation_b(),
        m.links(),
    )
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        arm: Arm::Paper,
        stage: Stage::Step,
        steps: 100_000,
        batches: 21,
        warmup: 0,
        print_model: false,
        print_sequence: false,
        integral: true,
        time_constant: 0.0,
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = |name: &str| args.next().ok_or(format!("{name}: missing value"));
        match flag.as_str() {
            "--arm" => {
                let v = value("--arm")?;
                a.arm = Arm::parse(&v).ok_or(format!("--arm: unknown arm {v:?} (paper, seven)"))?;
            }
            "--stage" => {
                let v = value("--stage")?;
                a.stage = match v.as_str() {
                    "step" => Stage::Step,
                    "kinematics_inertia" => Stage::KinematicsInertia,
                    "kin_inertia_disturbance" => Stage::KinInertiaDisturbance,
                    _ => {
                        return Err(format!(
                            "--stage: unknown stage {v:?} \
                             (step, kinematics_inertia, kin_inertia_disturbance)"
                        ))
                    }
                };
            }
            "--steps" => {
                let v = value("--steps")?;
                a.steps = v
                    .parse()
                    .map_err(|_| format!("--steps: not a count: {v:?}"))?;
            }
            "--batches" => {
                let v = value("--batches")?;
                a.batches = v
                    .parse()
                    .ok()
                    .filter(|b| *b > 0)
                    .ok_or(format!("--batches: not a positive count: {v:?}"))?;
            }
            "--warmup" => {
                let v = value("--warmup")?;
                a.warmup = v
                    .parse()
                    .map_err(|_| format!("--warmup: not a count: {v:?}"))?;
            }
            "--integral" => {
                a.integral = match value("--integral")?.as_str() {
                    "on" => true,
                    "off" => false,
                    v => return Err(format!("--integral: {v:?} is neither on nor off")),
                }
            }
            "--time-constant" => {
                let v = value("--time-constant")?;
                a.time_constant = v
                    .parse()
                    .map_err(|_| format!("--time-constant: not a number: {v:?}"))?;
            }
            "--print-model" => a.print_model = true,
            "--print-sequence" => a.print_sequence = true,
            other => {
                return Err(format!(
                    "unknown argument {other:?} \
                     (--arm, --stage, --steps, --batches, --warmup, --integral, \
                     --time-constant, --print-model, --print-sequence)"
                ))
            }
        }
    }
    Ok(a)
}

/// The model in the TOML schema of `examples/paper_hexarm.toml` (floats as
/// Rust's shortest round-trip representation).
fn model_toml(name: &str, m: &Model) -> String {
    let v3 = |v: &Vec3| format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z);
    let m3 = |a: &aerman_core::Mat3| {
        let row = |r: usize| format!("[{:?}, {:?}, {:?}]", a[(r, 0)], a[(r, 1)], a[(r, 2)]);
        format!("[{}, {}, {}]", row(0), row(1), row(2))
    };
    let r = m.rotors();
    let mut s = format!(
        "name = \"{name}\"\ngravity = {:?}\n[uav]\nmass = {:?}\ninertia = {}\n[rotors]\n\
         arm_length = {:?}\nthrust_coeff = {:?}\ntorque_coeff = {:?}\nmin_speed = {:?}\n\
         max_speed = {:?}\n{}[arm]\nbase_position = {}\nbase_rotation = {}\n",
        m.gravity(),
        m.uav().mass,
        m3(&m.uav().inertia_b),
        r.arm_length,
        r.thrust_coeff,
        r.torque_coeff,
        r.min_speed,
        r.max_speed,
        if r.time_constant > 0.0 {
            format!("time_constant = {:?}\n", r.time_constant)
        } else {
            String::new()
        },
        v3(m.base_position_b()),
        m3(m.base_rotation_b()),
    );
    for l in m.links() {
        s += &format!(
            "[[arm.links]]\ndh = {{ a = {:?}, alpha = {:?}, d = {:?}, theta_offset = {:?} }}\n\
             mass = {:?}\ncom = {}\ninertia = {}\n",
            l.a,
            l.alpha,
            l.d,
            l.theta_offset,
            l.mass,
            v3(&l.com_j),
            m3(&l.inertia_j)
        );
    }
    s
}

fn main() -> ExitCode {
    let a = match parse_args() {
        Ok(v) => v,
        Err(e) => {
            eprintln!("step_loop: {e}");
            return ExitCode::from(2);
        }
    };
    let model = match a
        .arm
        .model()
        .and_then(|m| with_time_constant(&m, a.time_constant))
    {
        Ok(m) => m,
        Err(e) => {
            eprintln!("step_loop: model refused: {e:?}");
            return ExitCode::FAILURE;
        }
    };
    if a.print_model {
        print!("{}", model_toml(a.arm.name(), &model));
        return ExitCode::SUCCESS;
    }
    let cfg = ControllerConfig {
        integral_gain: if a.integral {
            ControllerConfig::default().integral_gain
        } else {
            0.0
        },
        ..ControllerConfig::default()
    };
    let mut c = match Controller::new(&model, &pd_gains(), cfg) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("step_loop: controller refused: {e:?}");
            return ExitCode::FAILURE;
        }
    };
    let seq = sequence(&model, 1000);
    if a.print_sequence {
        let n = model.n_links();
        let mut out = std::io::stdout().lock();
        for m in &seq {
            let mut v: Vec<f64> = Vec::new();
            for x in [&m.position_n, &m.velocity_n, &m.euler, &m.omega_b] {
                v.extend(x.iter());
            }
            v.extend(m.q.iter().take(n));
            v.extend(m.qd.iter().take(n));
            v.extend(m.specific_force_b.unwrap_or_default().iter());
            let line: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
            if writeln!(out, "{}", line.join(" ")).is_err() {
                return ExitCode::FAILURE;
            }
        }
        return ExitCode::SUCCESS;
    }
    if a.stage == Stage::Step && a.warmup > 0 {
        // Untimed, not in the checksum: the filters reach their fixed point.
        black_box(run_steps(&mut c, &seq, a.warmup));
    }
    let mut per_call = Vec::with_capacity(a.batches);
    let mut checksum = 0.0;
    for _ in 0..a.batches {
        let t0 = Instant::now();
        checksum += match a.stage {
            Stage::Step => run_steps(&mut c, &seq, a.steps),
            Stage::KinematicsInertia => run_model(&model, &seq, a.steps, false),
            Stage::KinInertiaDisturbance => run_model(&model, &seq, a.steps, true),
        };
        let dt = t0.elapsed().as_secs_f64();
        per_call.push(dt * 1e9 / a.steps.max(1) as f64);
    }
    per_call.sort_by(f64::total_cmp);
    let median = per_call
        .get(per_call.len() / 2)
        .copied()
        .unwrap_or(f64::NAN);
    let min = per_call.first().copied().unwrap_or(f64::NAN);
    println!(
        "arm={} n_links={} stage={} steps={} batches={} ns_per_call_median={:.1} \
         ns_per_call_min={:.1} warmup={} controller_bytes={} integral={} time_constant={:?} \
         checksum={:?}",
        a.arm.name(),
        model.n_links(),
        a.stage.name(),
        a.steps,
        a.batches,
        median,
        min,
        a.warmup,
        core::mem::size_of::<Controller>(),
        if a.integral { "on" } else { "off" },
        a.time_constant,
        checksum
    );
    ExitCode::SUCCESS
}

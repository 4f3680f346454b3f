//! The rotor model in the loop: a plant written here (the core's rigid-body
//! dynamics of UAV and fixed arm, driven by rotors with a first-order lag
//! implemented independently of `aerman_core::rotor`) flown by the
//! controller with `reject_unmodelled`, so that whatever the estimator takes
//! for an unmodelled wrench is fed back. With the lag in the controller's
//! model (or measured rotor speeds), the unmodelled force it sees stays at
//! round-off and filter level; without it, the lag comes back as a
//! disturbance.

// Test code: the library's no-panic lints do not apply to the harness.
#![allow(clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use aerman_core::allocation::{Allocator, RotorVec, MAX_ROTORS};
use aerman_core::arm::ArmKinematics;
use aerman_core::control::{Controller, ControllerConfig, GainMatrix, Setpoint};
use aerman_core::estimator::{model_accelerations, Measurement};
use aerman_core::fixtures::paper_model;
use aerman_core::inertia::InertiaParams;
use aerman_core::rotation::EulerTrig;
use aerman_core::{Model, Real, RotorParams, Vec3, MAX_LINKS};

const DT: Real = 1e-3;
const Q: [Real; 2] = [0.0, -1.5];

fn with_time_constant(tc: Real) -> Model {
    let m = paper_model();
    let rotors = RotorParams {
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
    .expect("valid model")
}

fn pd_gains() -> GainMatrix {
    GainMatrix::from_fn(|r, c| match (r, c) {
        (r, c) if r < 3 && c == r => -6.0,
        (r, c) if r < 3 && c == r + 3 => -5.0,
        (r, c) if r >= 3 && c == r + 3 => -150.0,
        (r, c) if r >= 3 && c == r + 6 => -25.0,
        _ => 0.0,
    })
}

/// The plant's state at one instant and the accelerations it has there.
#[derive(Clone, Copy)]
struct State {
    p: Vec3,
    v: Vec3,
    euler: Vec3,
    omega: Vec3,
    v_dot: Vec3,
    omega_dot: Vec3,
}

struct Plant {
    model: Model,
    alloc: Allocator,
    ip: InertiaParams,
    decay: Real,
    speeds: [Real; MAX_ROTORS],
    x: State,
}

impl Plant {
    fn new(model: &Model, time_constant: Real, hover: [Real; MAX_ROTORS]) -> Self {
        let mut kin = ArmKinematics::default();
        kin.update(model, &Q, &[0.0; 2], Some(&[0.0; 2]))
            .expect("kinematics");
        let mut p = Self {
            model: *model,
            alloc: Allocator::new(model.rotors()),
            ip: InertiaParams::from_kinematics(model, &kin),
            // The plant's own discretisation of dω/dt = (ω_c − ω)/τ for a
            // held command: ω⁺ = e ω + (1 − e) ω_c.
            decay: if time_constant > 0.0 {
                (-DT / time_constant).exp()
            } else {
                0.0
            },
            speeds: hover,
            x: State {
                p: Vec3::zeros(),
                v: Vec3::zeros(),
                euler: Vec3::zeros(),
                omega: Vec3::zeros(),
                v_dot: Vec3::zeros(),
                omega_dot: Vec3::zeros(),
            },
        };
        p.accelerations();
        p
    }

    fn accelerations(&mut self) {
        let w = self.alloc.wrench(&RotorVec::from(self.speeds));
        let rot = EulerTrig::new(&self.x.euler).rotation();
        let (vd, wd) = model_accelerations(
            &self.model,
            &self.ip,
            &rot,
            &self.x.omega,
            w.thrust,
            &w.torque_b,
        )
        .expect("accelerations");
        self.x.v_dot = vd;
        self.x.omega_dot = wd;
    }

    /// One control step: the rotors move toward the command, then the body
    /// is integrated (semi-implicit Euler, 10 substeps).
    fn step(&mut self, command: &[Real; MAX_ROTORS]) {
        for (w, c) in self.speeds.iter_mut().zip(command) {
            *w = self.decay * *w + (1.0 - self.decay) * c;
        }
        let h = DT / 10.0;
        for _ in 0..10 {
            self.accelerations();
            let x = &mut self.x;
            x.v += x.v_dot * h;
            x.p += x.v * h;
            x.omega += x.omega_dot * h;
            let t = EulerTrig::new(&x.euler)
                .euler_rate_matrix()
                .expect("not at gimbal lock");
            x.euler += t * x.omega * h;
        }
        self.accelerations();
    }

    fn measurement(&self, x: &State, telemetry: Option<[Real; MAX_ROTORS]>) -> Measurement {
        let rot = EulerTrig::new(&x.euler).rotation();
        let g = Vec3::new(0.0, 0.0, self.model.gravity());
        let mut q = [0.0; MAX_LINKS];
        q[..2].copy_from_slice(&Q);
        Measurement {
            position_n: x.p,
            velocity_n: x.v,
            euler: x.euler,
            omega_b: x.omega,
            q,
            qd: [0.0; MAX_LINKS],
            qdd: Some([0.0; MAX_LINKS]),
            specific_force_b: Some(rot.transpose() * (x.v_dot - g)),
            rotor_speeds: telemetry,
        }
    }
}

/// Largest `‖F_u‖` (N) the controller reports over seconds 0.5-2 of a
/// flight along a vertical and a lateral sine, with plant rotors of
/// `plant_tc` s, a controller model of `model_tc` s, a measurement latency
/// of `delay` steps (known to the controller) and, with `telemetry`, the
/// plant's rotor speeds measured.
fn max_unmodelled_force(model_tc: Real, plant_tc: Real, delay: usize, telemetry: bool) -> Real {
    let model = with_time_constant(model_tc);
    let cfg = ControllerConfig {
        reject_unmodelled: true,
        delay_steps: delay as u32,
        ..ControllerConfig::default()
    };
    let mut c = Controller::new(&model, &pd_gains(), cfg).expect("controller");
    let mut plant = Plant::new(&model, plant_tc, *c.hover_speeds());
    // Past states and the rotor speeds acting on them, newest last.
    let mut past: Vec<(State, [Real; MAX_ROTORS])> = vec![(plant.x, plant.speeds)];
    let mut worst: Real = 0.0;
    for k in 0..2000 {
        let t = k as Real * DT;
        let (x, speeds) = past[past.len().saturating_sub(1 + delay)];
        let m = plant.measurement(&x, telemetry.then_some(speeds));
        let w = 2.0 * core::f64::consts::PI;
        let sp = Setpoint {
            position_n: Vec3::new(0.05 * (w * t).sin(), 0.0, 0.05 * (w * t).sin()),
            velocity_n: Vec3::new(0.05 * w * (w * t).cos(), 0.0, 0.05 * w * (w * t).cos()),
            ..Setpoint::default()
        };
        let out = c.step(&m, &sp);
        assert_eq!(out.status.0 & !1, 0, "step {k}: {:?}", out.status);
        plant.step(&out.rotor_speeds);
        past.push((plant.x, plant.speeds));
        if t >= 0.5 {
            worst = worst.max(out.f_unmodelled_n.norm());
        }
    }
    worst
}

/// Measured with these settings: 1.5e-2 N with the lag modelled, with
/// telemetry or with a latency of 3 steps, as with ideal rotors (1.0e-2 N:
/// the filters' own lag on the 1 Hz manoeuvre); 3.4 N with the lag ignored.
/// Bounds: 3× the ideal-rotor figure, and the ignored lag 20× above (220×
/// measured).
#[test]
fn the_lag_is_not_a_disturbance() {
    let modelled = max_unmodelled_force(0.05, 0.05, 0, false);
    let ignored = max_unmodelled_force(0.0, 0.05, 0, false);
    let telemetry = max_unmodelled_force(0.0, 0.05, 0, true);
    let delayed = max_unmodelled_force(0.05, 0.05, 3, false);
    let ideal = max_unmodelled_force(0.0, 0.0, 0, false);
    eprintln!("F_u: modelled {modelled:.2e}, ignored {ignored:.2e}, telemetry {telemetry:.2e}, delayed {delayed:.2e}, ideal {ideal:.2e}");
    assert!(ignored > 1.0, "without the lag model: {ignored}");
    for (name, v) in [
        ("modelled", modelled),
        ("telemetry", telemetry),
        ("delayed", delayed),
    ] {
        assert!(
            v < 3.0 * ideal.max(1e-3),
            "{name}: {v} vs ideal rotors {ideal}"
        );
        assert!(ignored > 20.0 * v, "{name}: {v} vs ignored {ignored}");
    }
}

//! `identify_payload` in the loop: a plant written here (the core's exact
//! rigid-body dynamics of UAV and arm, the joints driven along sinusoids,
//! ideal rotors) carrying a payload the controller's model does not have.
//! The controller identifies it inside its step and flies with it; with no
//! payload, identification changes nothing that matters.

// Test code: the library's no-panic lints do not apply to the harness.
#![allow(clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use aerman_core::allocation::{Allocator, RotorVec, MAX_ROTORS};
use aerman_core::arm::ArmKinematics;
use aerman_core::control::{ControlStatus, Controller, ControllerConfig, GainMatrix, Setpoint};
use aerman_core::estimator::{model_accelerations, Measurement};
use aerman_core::fixtures::paper_model;
use aerman_core::inertia::InertiaParams;
use aerman_core::rotation::EulerTrig;
use aerman_core::{Model, Real, Vec3, MAX_LINKS};

const DT: Real = 1e-3;

fn pd_gains() -> GainMatrix {
    GainMatrix::from_fn(|r, c| match (r, c) {
        (r, c) if r < 3 && c == r => -6.0,
        (r, c) if r < 3 && c == r + 3 => -5.0,
        (r, c) if r >= 3 && c == r + 3 => -150.0,
        (r, c) if r >= 3 && c == r + 6 => -25.0,
        _ => 0.0,
    })
}

/// The joints at `t`: `(q, q̇, q̈)`, both joints on sinusoids.
fn arm(t: Real) -> ([Real; 2], [Real; 2], [Real; 2]) {
    let (a, w) = ([0.6, 0.5], [1.3, 1.9]);
    let q0 = [0.0, -1.5];
    let mut out = ([0.0; 2], [0.0; 2], [0.0; 2]);
    for j in 0..2 {
        out.0[j] = q0[j] + a[j] * (w[j] * t).sin();
        out.1[j] = a[j] * w[j] * (w[j] * t).cos();
        out.2[j] = -a[j] * w[j] * w[j] * (w[j] * t).sin();
    }
    out
}

struct Plant {
    model: Model,
    alloc: Allocator,
    speeds: [Real; MAX_ROTORS],
    t: Real,
    p: Vec3,
    v: Vec3,
    euler: Vec3,
    omega: Vec3,
    v_dot: Vec3,
}

impl Plant {
    fn accelerations(&self, t: Real) -> (Vec3, Vec3) {
        let (q, qd, qdd) = arm(t);
        let mut kin = ArmKinematics::default();
        kin.update(&self.model, &q, &qd, Some(&qdd))
            .expect("kinematics");
        let ip = InertiaParams::from_kinematics(&self.model, &kin);
        let w = self.alloc.wrench(&RotorVec::from(self.speeds));
        let rot = EulerTrig::new(&self.euler).rotation();
        model_accelerations(&self.model, &ip, &rot, &self.omega, w.thrust, &w.torque_b)
            .expect("accelerations")
    }

    /// Ideal rotors at the command, then 10 semi-implicit Euler substeps.
    fn step(&mut self, command: &[Real; MAX_ROTORS]) {
        self.speeds = *command;
        let h = DT / 10.0;
        for _ in 0..10 {
            let (vd, wd) = self.accelerations(self.t);
            self.v += vd * h;
            self.p += self.v * h;
            self.omega += wd * h;
            let t = EulerTrig::new(&self.euler)
                .euler_rate_matrix()
                .expect("not at gimbal lock");
            self.euler += t * self.omega * h;
            self.t += h;
        }
        self.v_dot = self.accelerations(self.t).0;
    }

    fn measurement(&self) -> Measurement {
        let rot = EulerTrig::new(&self.euler).rotation();
        let g = Vec3::new(0.0, 0.0, self.model.gravity());
        let (q, qd, qdd) = arm(self.t);
        let (mut qf, mut qdf, mut qddf) = ([0.0; MAX_LINKS], [0.0; MAX_LINKS], [0.0; MAX_LINKS]);
        qf[..2].copy_from_slice(&q);
        qdf[..2].copy_from_slice(&qd);
        qddf[..2].copy_from_slice(&qdd);
        Measurement {
            position_n: self.p,
            velocity_n: self.v,
            euler: self.euler,
            omega_b: self.omega,
            q: qf,
            qd: qdf,
            qdd: Some(qddf),
            specific_force_b: Some(rot.transpose() * (self.v_dot - g)),
            rotor_speeds: Some(self.speeds),
        }
    }
}

struct Flight {
    /// Mean horizontal position error over the last `tail` seconds, m.
    mean_xy: Real,
    controller: Controller,
    rejected: usize,
}

/// `seconds` of hover at the origin with the arm moving, the plant `truth`,
/// the controller built on the nominal paper model.
fn fly(truth: &Model, identify: bool, seconds: Real, tail: Real) -> Flight {
    let cfg = ControllerConfig {
        identify_payload: identify,
        ..ControllerConfig::default()
    };
    fly_with(truth, cfg, seconds, tail)
}

fn fly_with(truth: &Model, cfg: ControllerConfig, seconds: Real, tail: Real) -> Flight {
    fly_grasp(truth, (Real::INFINITY, truth), cfg, seconds, tail)
}

/// As [`fly_with`], the plant becoming `grasp.1` at `grasp.0` s.
fn fly_grasp(
    truth: &Model,
    grasp: (Real, &Model),
    cfg: ControllerConfig,
    seconds: Real,
    tail: Real,
) -> Flight {
    let mut c = Controller::new(&paper_model(), &pd_gains(), cfg).expect("controller");
    let mut plant = Plant {
        model: *truth,
        alloc: Allocator::new(truth.rotors()),
        speeds: *c.hover_speeds(),
        t: 0.0,
        p: Vec3::zeros(),
        v: Vec3::zeros(),
        euler: Vec3::zeros(),
        omega: Vec3::zeros(),
        v_dot: Vec3::zeros(),
    };
    plant.v_dot = plant.accelerations(0.0).0;
    let steps = (seconds / DT) as usize;
    let from = ((seconds - tail) / DT) as usize;
    let (mut sum, mut count, mut rejected) = (0.0, 0usize, 0usize);
    for k in 0..steps {
        if plant.t >= grasp.0 - 0.5 * DT && plant.model != *grasp.1 {
            plant.model = *grasp.1;
            plant.alloc = Allocator::new(grasp.1.rotors());
        }
        let out = c.step(&plant.measurement(), &Setpoint::default());
        let bad = ControlStatus::INPUT_REJECTED
            | ControlStatus::NUMERIC_FAULT
            | ControlStatus::GIMBAL_LOCK;
        assert_eq!(out.status.0 & bad, 0, "step {k}: {:?}", out.status);
        if out.status.has(ControlStatus::PAYLOAD_REJECTED) {
            rejected += 1;
        }
        plant.step(&out.rotor_speeds);
        if k >= from {
            sum += (plant.p.x * plant.p.x + plant.p.y * plant.p.y).sqrt();
            count += 1;
        }
    }
    Flight {
        mean_xy: sum / count as Real,
        controller: c,
        rejected,
    }
}

/// The payload of the grasp experiment's heaviest case, identified in the
/// loop within 2 % and 2 mm after 12 s (measured: 1e-5 kg, 7.4e-5 m), and
/// the mean horizontal error over the last 4 s at most 0.3 × that with the
/// nominal model (measured 5.2 mm against 31.4 mm, 0.16 ×).
#[test]
fn a_payload_is_identified_and_applied_in_the_loop() {
    let (mass, com) = (0.3, Vec3::new(0.04, -0.02, 0.01));
    let truth = paper_model()
        .with_payload(mass, &com, None)
        .expect("payload");
    let on = fly(&truth, true, 12.0, 4.0);
    let off = fly(&truth, false, 12.0, 4.0);
    let (m, c, link) = on.controller.payload().expect("a payload applied");
    let e = on.controller.payload_estimate();
    eprintln!(
        "applied {m:.5} kg at {c:?} (estimate {:.5} kg, {:?}, converged {}); mean xy on {:.3e} off {:.3e} m",
        e.mass, e.com, e.converged, on.mean_xy, off.mean_xy
    );
    assert_eq!(link, 2);
    assert!(e.converged);
    assert!((m - mass).abs() < 0.02 * mass, "mass {m}");
    assert!((c - com).norm() < 2e-3, "com {c:?}");
    assert_eq!(on.rejected, 0);
    assert!(
        on.mean_xy < 0.3 * off.mean_xy,
        "{} vs {}",
        on.mean_xy,
        off.mean_xy
    );
}

/// An estimate beyond the bounds (here a mass limit of 2 % of the
/// vehicle, 0.1 kg, against the 0.3 kg held) is refused, flagged
/// `PAYLOAD_REJECTED`, and the nominal model stays in use.
#[test]
fn an_estimate_beyond_the_bounds_is_refused_and_flagged() {
    let truth = paper_model()
        .with_payload(0.3, &Vec3::new(0.04, 0.0, 0.0), None)
        .expect("payload");
    let mut cfg = ControllerConfig {
        identify_payload: true,
        ..ControllerConfig::default()
    };
    cfg.payload_limits.max_mass_fraction = 0.02;
    let f = fly_with(&truth, cfg, 4.0, 1.0);
    assert!(f.controller.payload().map_or(0.0, |p| p.0) <= 0.1);
    assert!(f.rejected > 1000, "rejected {} steps", f.rejected);
    assert_eq!(
        ControlStatus::NAMES[9],
        (ControlStatus::PAYLOAD_REJECTED, "payload_rejected")
    );
}

/// No payload: the identified mass stays below 0.01 kg and the mean
/// horizontal error is within 1.05 × that without identification.
#[test]
fn without_a_payload_identification_changes_nothing_that_matters() {
    let truth = paper_model();
    let on = fly(&truth, true, 8.0, 6.0);
    let off = fly(&truth, false, 8.0, 6.0);
    let m = on.controller.payload().map_or(0.0, |p| p.0);
    let e = on.controller.payload_estimate();
    eprintln!(
        "no payload: applied {m:.2e} kg, estimate {:.2e} kg; mean xy on {:.3e} off {:.3e} m",
        e.mass, on.mean_xy, off.mean_xy
    );
    assert!(m.abs() < 0.01 && e.mass.abs() < 0.01);
    assert!(
        on.mean_xy <= 1.05 * off.mean_xy,
        "{} vs {}",
        on.mean_xy,
        off.mean_xy
    );
}

/// The truth's rotors give 6 % less thrust than the model's; 0.3 kg is
/// grasped at 3 s. With the model-error baseline over the first 2 s the
/// controller identifies the payload in the loop (measured 12 s after the
/// grasp: 2.5e-5 kg and 0.76 mm off; bars 2 % and 2 mm); without it the
/// estimate is 0.61 kg, the thrust deficit read as payload (asserted
/// > 0.1 kg off).
#[test]
fn a_baseline_keeps_a_thrust_error_out_of_the_payload_in_the_loop() {
    let nominal = paper_model();
    let r = nominal.rotors();
    let rotors = aerman_core::RotorParams {
        thrust_coeff: r.thrust_coeff * 0.94,
        torque_coeff: r.torque_coeff * 0.94,
        ..*r
    };
    let (p, rot) = (*nominal.base_position_b(), *nominal.base_rotation_b());
    let weak = Model::new(
        nominal.gravity(),
        *nominal.uav(),
        rotors,
        p,
        rot,
        nominal.links(),
    )
    .expect("model");
    let (mass, com) = (0.3, Vec3::new(0.04, -0.02, 0.01));
    let held = weak.with_payload(mass, &com, None).expect("payload");
    let mut cfg = ControllerConfig {
        identify_payload: true,
        ..ControllerConfig::default()
    };
    cfg.payload.baseline_time = 2.0;
    let f = fly_grasp(&weak, (3.0, &held), cfg, 15.0, 4.0);
    let e = f.controller.payload_estimate();
    assert!((e.mass - mass).abs() < 0.02 * mass, "mass {}", e.mass);
    assert!((e.com - com).norm() < 2e-3, "com {:?}", e.com);
    cfg.payload.baseline_time = 0.0;
    let plain = fly_grasp(&weak, (3.0, &held), cfg, 15.0, 4.0);
    let e = plain.controller.payload_estimate();
    assert!((e.mass - mass).abs() > 0.1, "mass {}", e.mass);
}

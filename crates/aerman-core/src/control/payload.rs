//! The controller with a payload (`docs/derivations.md#payload`): the
//! payload set by the caller ([`Controller::set_payload`]) or identified
//! inside the step (`ControllerConfig::identify_payload`), folded into the
//! model the estimator and the loops use.

use super::{hover_speeds, ControlStatus, Controller};
use crate::arm::ArmKinematics;
use crate::error::{ErrorKind, Field, ModelError};
use crate::estimator::Measurement;
use crate::model::Model;
use crate::payload::COM_MASS_FLOOR;
use crate::payload::{folded_link, PayloadEstimate, PayloadInputs, PayloadStatus, Theta};
use crate::rotation::EulerTrig;
use crate::{math, Real, Vec3};

impl Controller {
    /// Fly with a point mass `mass` (kg, ≥ 0) at `com` (m, in Σ_j: the
    /// frame of link `link`'s `com_j`; `link` 1-based, `None` = the last)
    /// held by the arm: from the next step on the controller uses exactly
    /// `nominal.with_payload(mass, com, link)`, `nominal` the model it was
    /// built with ([`Model::with_payload`]; its estimator, the system mass
    /// of the outer loop and the reference, the hover command). Replaces
    /// any previous payload; `mass = 0` returns to the nominal model. The
    /// filters keep their state; no allocation. On error nothing changes.
    pub fn set_payload(
        &mut self,
        mass: Real,
        com: &Vec3,
        link: Option<usize>,
    ) -> Result<(), ModelError> {
        let j = self.estimator.model().link_index(link)?;
        let theta = Theta::new(mass, mass * com.x, mass * com.y, mass * com.z);
        self.apply_payload(j, mass, com, &theta)
    }

    /// The nominal model with `mass` at `com` on link `j` (0-based), `theta`
    /// recorded as the payload in use; in place (no model copy), the
    /// result equal to `nominal.with_payload` bit for bit.
    fn apply_payload(
        &mut self,
        j: usize,
        mass: Real,
        com: &Vec3,
        theta: &Theta,
    ) -> Result<(), ModelError> {
        let previous = self.payload_nominal;
        let m = self.estimator.model_mut();
        let nominal_link = match previous {
            Some((k, l)) if k == j => l,
            _ => m
                .links()
                .get(j)
                .copied()
                .ok_or(ModelError::new(Field::ArmLinks, ErrorKind::BadRange))?,
        };
        let folded = folded_link(&nominal_link, mass, com, j)?;
        if let Some((k, l)) = &previous {
            m.replace_link(*k, l);
        }
        m.replace_link(j, &folded);
        let (ms, g) = (m.mass_total(), m.gravity());
        let hover = hover_speeds(&self.allocator, m);
        self.position.set_mass(ms);
        self.reference.set_mass(ms);
        self.hover_speeds = hover;
        // The axes lost at hover depend on the weight the rotors carry.
        self.lost = self.allocator.hover_lost(ms * g);
        if mass == 0.0 {
            self.payload_nominal = None;
            self.payload_theta = Theta::zeros();
        } else {
            self.payload_nominal = Some((j, nominal_link));
            self.payload_theta = *theta;
        }
        Ok(())
    }

    /// The payload estimator's estimate now (`identify_payload`; the prior
    /// without it): `(m_p, m_p c_p)` relative to the nominal model.
    pub fn payload_estimate(&self) -> PayloadEstimate {
        self.payload.estimate(PayloadStatus::default(), None)
    }

    /// `identify_payload`: one estimator update from this step's
    /// measurement, then the applied payload one rate-limited
    /// step toward a converged estimate inside the bounds
    /// (`docs/derivations.md#payload`); `PAYLOAD_REJECTED` otherwise. Runs
    /// before the control law, which then uses the model it left. Not
    /// inlined: its kinematics and model copy stay off the step's frame.
    #[inline(never)]
    pub(super) fn identify(
        &mut self,
        m: &Measurement,
        trig: &EulerTrig,
        status: &mut ControlStatus,
    ) {
        let (Some(f), Some(speeds)) = (m.specific_force_b, m.rotor_speeds) else {
            return;
        };
        // ω̇_b and q̈ differenced from the measurement (the estimator's are
        // smoothed, and their lag biases the regression), a known q̈ as it is.
        let Some((wd, qdd_diff)) = self.payload.differences(&m.omega_b, &m.qd) else {
            return;
        };
        let qdd = m.qdd.unwrap_or(qdd_diff);
        let n = self.estimator.model().n_links();
        let inp = PayloadInputs::from_measurement(m, trig, wd, f, &qdd, speeds, n);
        let mut kin = ArmKinematics::default();
        let model = self.estimator.model();
        let e = self
            .payload
            .update(model, &mut kin, &self.payload_theta, &self.allocator, &inp);
        if !e.status.applied() || !e.converged {
            return;
        }
        let lim = self.cfg.payload_limits;
        let nominal_ms = model.mass_total() - self.payload_theta.x;
        let far = e.mass >= COM_MASS_FLOOR && e.com.norm() > lim.max_radius;
        if e.mass < -self.cfg.payload.mass_std || e.mass > lim.max_mass_fraction * nominal_ms || far
        {
            status.set(ControlStatus::PAYLOAD_REJECTED);
            return;
        }
        let target = if e.mass >= lim.min_mass.max(COM_MASS_FLOOR) {
            e.theta
        } else {
            Theta::zeros()
        };
        let d = target - self.payload_theta;
        let (dm, ds) = (math::abs(d.x), d.fixed_rows::<3>(1).amax());
        if dm == 0.0 && ds == 0.0 {
            return;
        }
        let dt = self.cfg.dt;
        let mut a: Real = 1.0;
        if dm > lim.mass_rate * dt {
            a = a.min(lim.mass_rate * dt / dm);
        }
        if ds > lim.moment_rate * dt {
            a = a.min(lim.moment_rate * dt / ds);
        }
        let theta = self.payload_theta + d * a;
        let (mass, com) = if theta.x > 0.0 {
            (theta.x, Vec3::new(theta.y, theta.z, theta.w) / theta.x)
        } else {
            (0.0, Vec3::zeros())
        };
        if self
            .apply_payload(self.payload.link(), mass, &com, &theta)
            .is_err()
        {
            status.set(ControlStatus::PAYLOAD_REJECTED);
        }
    }

    /// The model the controller was built with (without the payload of
    /// [`Controller::set_payload`]).
    pub fn nominal_model(&self) -> Model {
        let mut m = *self.estimator.model();
        if let Some((j, l)) = &self.payload_nominal {
            m.replace_link(*j, l);
        }
        m
    }

    /// The payload in use: `(m_p kg, c_p m in Σ_j, link 1-based)`, `None`
    /// for the nominal model.
    pub fn payload(&self) -> Option<(Real, Vec3, usize)> {
        let (j, _) = self.payload_nominal?;
        let t = &self.payload_theta;
        let m = t.x;
        Some((m, Vec3::new(t.y, t.z, t.w) / m, j + 1))
    }
}

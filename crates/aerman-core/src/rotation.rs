//! Attitude kinematics: eq18 and the Euler-rate map of eq19.

use crate::error::{ErrorKind, Input, InputError};
use crate::{math, Mat3, Real, Vec3};

/// |cos θ| below which T(Φ) is treated as singular.
pub const GIMBAL_LOCK_COS: Real = 1e-6;

/// Sines and cosines of the three Euler angles, computed once per step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerTrig {
    /// `sin φ`.
    pub sphi: Real,
    /// `cos φ`.
    pub cphi: Real,
    /// `sin θ`.
    pub stheta: Real,
    /// `cos θ`.
    pub ctheta: Real,
    /// `sin ψ`.
    pub spsi: Real,
    /// `cos ψ`.
    pub cpsi: Real,
}

impl EulerTrig {
    /// `euler` = (φ, θ, ψ), rad.
    #[cfg_attr(not(aerman_size), inline(always))]
    pub fn new(euler: &Vec3) -> Self {
        let (sphi, cphi) = math::sin_cos(euler.x);
        let (stheta, ctheta) = math::sin_cos(euler.y);
        let (spsi, cpsi) = math::sin_cos(euler.z);
        Self {
            sphi,
            cphi,
            stheta,
            ctheta,
            spsi,
            cpsi,
        }
    }

    /// eq18: `^I R_B = Rz(ψ) Ry(θ) Rx(φ)`, Σ_B → Σ_I.
    pub fn rotation(&self) -> Mat3 {
        let Self {
            sphi: sf,
            cphi: cf,
            stheta: st,
            ctheta: ct,
            spsi: sp,
            cpsi: cp,
        } = *self;
        Mat3::new(
            ct * cp,
            sf * st * cp - cf * sp,
            cf * st * cp + sf * sp,
            ct * sp,
            sf * st * sp + cf * cp,
            cf * st * sp - sf * cp,
            -st,
            sf * ct,
            cf * ct,
        )
    }

    fn check_gimbal(&self) -> Result<(), InputError> {
        if math::abs(self.ctheta) < GIMBAL_LOCK_COS {
            Err(InputError::new(Input::Euler, ErrorKind::GimbalLock))
        } else {
            Ok(())
        }
    }

    /// eq19: `T(Φ)` with `Φ̇ = T(Φ) ω_b`. Errors at θ = ±π/2.
    pub fn euler_rate_matrix(&self) -> Result<Mat3, InputError> {
        self.check_gimbal()?;
        let (sf, cf, ct, st) = (self.sphi, self.cphi, self.ctheta, self.stheta);
        let tt = st / ct;
        Ok(Mat3::new(
            1.0,
            sf * tt,
            cf * tt,
            0.0,
            cf,
            -sf,
            0.0,
            sf / ct,
            cf / ct,
        ))
    }

    /// `T(Φ)⁻¹`, the map `ω_b = T⁻¹ Φ̇`; defined for every attitude.
    pub fn euler_rate_matrix_inv(&self) -> Mat3 {
        let (sf, cf, ct, st) = (self.sphi, self.cphi, self.ctheta, self.stheta);
        Mat3::new(1.0, 0.0, -st, 0.0, cf, sf * ct, 0.0, -sf, cf * ct)
    }

    /// `Ṫ(Φ, Φ̇)`, the time derivative of `T(Φ)` along `Φ̇` (rad/s).
    pub fn euler_rate_matrix_dot(&self, euler_dot: &Vec3) -> Result<Mat3, InputError> {
        self.check_gimbal()?;
        let (sf, cf, ct, st) = (self.sphi, self.cphi, self.ctheta, self.stheta);
        let (fd, td) = (euler_dot.x, euler_dot.y);
        let tt = st / ct;
        let sec2 = 1.0 / (ct * ct);
        // d(tanθ)/dt = sec²θ θ̇ ; d(secθ)/dt = secθ tanθ θ̇
        let dsec = tt / ct * td;
        Ok(Mat3::new(
            0.0,
            cf * fd * tt + sf * sec2 * td,
            -sf * fd * tt + cf * sec2 * td,
            0.0,
            -sf * fd,
            -cf * fd,
            0.0,
            cf * fd / ct + sf * dsec,
            -sf * fd / ct + cf * dsec,
        ))
    }
}

/// eq18 from the angles; see [`EulerTrig::rotation`].
pub fn rotation_zyx(euler: &Vec3) -> Mat3 {
    EulerTrig::new(euler).rotation()
}

/// Skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
#[cfg_attr(aerman_size, inline(never))]
pub fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The columns of `m`.
pub(crate) fn columns(m: &Mat3) -> [Vec3; 3] {
    [
        Vec3::new(m.m11, m.m21, m.m31),
        Vec3::new(m.m12, m.m22, m.m32),
        Vec3::new(m.m13, m.m23, m.m33),
    ]
}

/// The matrix of columns `c0`, `c1`, `c2`.
pub(crate) fn from_columns(c0: &Vec3, c1: &Vec3, c2: &Vec3) -> Mat3 {
    Mat3::new(c0.x, c1.x, c2.x, c0.y, c1.y, c2.y, c0.z, c1.z, c2.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rx(a: Real) -> Mat3 {
        let (s, c) = a.sin_cos();
        Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
    }
    fn ry(a: Real) -> Mat3 {
        let (s, c) = a.sin_cos();
        Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
    }
    fn rz(a: Real) -> Mat3 {
        let (s, c) = a.sin_cos();
        Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    }

    #[test]
    fn eq18_is_rz_ry_rx() {
        let e = Vec3::new(0.3, -0.7, 2.1);
        let r = rotation_zyx(&e);
        let expect = rz(e.z) * ry(e.y) * rx(e.x);
        assert!((r - expect).norm() < crate::tol::scaled(1e-14));
        assert!((r.transpose() * r - Mat3::identity()).norm() < crate::tol::scaled(1e-14));
    }

    #[test]
    #[cfg_attr(
        feature = "f32",
        ignore = "central differences with an f64 step: no significant digits in f32"
    )]
    fn t_inverse_and_derivative() {
        let e = Vec3::new(0.4, 0.5, -1.0);
        let ed = Vec3::new(0.7, -1.3, 0.2);
        let tr = EulerTrig::new(&e);
        let t = tr.euler_rate_matrix().unwrap_or_else(|_| Mat3::zeros());
        assert!(
            (t * tr.euler_rate_matrix_inv() - Mat3::identity()).norm() < crate::tol::scaled(1e-13)
        );
        let h = 1e-6;
        let tp = EulerTrig::new(&(e + ed * h))
            .euler_rate_matrix()
            .unwrap_or_else(|_| Mat3::zeros());
        let tm = EulerTrig::new(&(e - ed * h))
            .euler_rate_matrix()
            .unwrap_or_else(|_| Mat3::zeros());
        let fd = (tp - tm) / (2.0 * h);
        let td = tr
            .euler_rate_matrix_dot(&ed)
            .unwrap_or_else(|_| Mat3::zeros());
        assert!((fd - td).norm() < 1e-8, "{}", (fd - td).norm());
    }

    #[test]
    fn gimbal_lock_is_an_error() {
        let e = Vec3::new(0.1, crate::math::consts::FRAC_PI_2, 0.0);
        let tr = EulerTrig::new(&e);
        assert_eq!(
            tr.euler_rate_matrix(),
            Err(InputError::new(Input::Euler, ErrorKind::GimbalLock))
        );
    }
}

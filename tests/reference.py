"""Independent numpy reference of the model half of Zhang et al. (eq14-eq21).

Written from the paper and docs/derivations.md, not from the Rust core; it is a
test oracle and is not shipped in the package. Conventions (docs/derivations.md#frames):

* Σ_I is NED (gravity ``+g e3``), Σ_B is FRD with origin O at the UAV's CoM.
* Euler angles (roll φ, pitch θ, yaw ψ), Z-Y-X: ``R = Rz(ψ) Ry(θ) Rx(φ)`` (eq18)
  maps Σ_B vectors into Σ_I.
* Arm: the base frame Σ_0 sits at the fixed pose ``^B T_0``; standard DH
  ``T_{j-1,j} = Rz(q_j + offset_j) Tz(d_j) Tx(a_j) Rx(alpha_j)``; joint j turns
  about z_{j-1} through o_{j-1}.
* Link CoM ``^B p_cj = ^B o_j + ^B R_j ^j p_cj`` (eq14 corrected,
  docs/derivations.md#eq14).
* Everything arm-related is relative to Σ_B and about O.

The time derivative of the CoM Jacobians is computed analytically, column by
column, from the rates of the joint axes and of the joint origins
(``ż_k = ω_k × z_k``, ``ȯ_k`` from the Jacobian of the origin).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

E3 = np.array([0.0, 0.0, 1.0])


# ---------------------------------------------------------------------------
# rotations
# ---------------------------------------------------------------------------
def skew(v: Sequence[float]) -> np.ndarray:
    """Skew(v) with Skew(v) w = v × w."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_zyx(euler: Sequence[float]) -> np.ndarray:
    """eq18: ^I R_B = Rz(ψ) Ry(θ) Rx(φ) for euler = (φ, θ, ψ)."""
    phi, theta, psi = euler
    return rot_z(psi) @ rot_y(theta) @ rot_x(phi)


def euler_from_matrix(r: np.ndarray) -> np.ndarray:
    """Inverse of :func:`euler_zyx` for |θ| < π/2: returns (φ, θ, ψ)."""
    theta = -np.arcsin(np.clip(r[2, 0], -1.0, 1.0))
    phi = np.arctan2(r[2, 1], r[2, 2])
    psi = np.arctan2(r[1, 0], r[0, 0])
    return np.array([phi, theta, psi])


def homogeneous(r: np.ndarray, p: Sequence[float]) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = r
    t[:3, 3] = p
    return t


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha) as a 4×4 homogeneous matrix."""
    rz = homogeneous(rot_z(theta), np.zeros(3))
    tz = homogeneous(np.eye(3), [0.0, 0.0, d])
    tx = homogeneous(np.eye(3), [a, 0.0, 0.0])
    rx = homogeneous(rot_x(alpha), np.zeros(3))
    return rz @ tz @ tx @ rx


# ---------------------------------------------------------------------------
# the arm
# ---------------------------------------------------------------------------
@dataclass
class RefLink:
    a: float
    alpha: float
    d: float
    theta_offset: float
    mass: float
    com: np.ndarray  # ^j p_cj, (3,)
    inertia: np.ndarray  # I_j about the link CoM in Σ_j, (3, 3)


@dataclass
class RefState:
    """Everything the reference computes at one joint state (Σ_B, about O)."""

    origins: np.ndarray  # (n+1, 3): o_0 .. o_n
    rotations: np.ndarray  # (n+1, 3, 3): R_0 .. R_n
    coms: np.ndarray  # (n, 3): p_cj
    jacobians: np.ndarray  # (n, 6, n): J_cj, rows linear then angular
    jdot_qd: np.ndarray  # (n, 6): J̇_cj q̇
    v: np.ndarray  # (n, 3): v_cj
    w: np.ndarray  # (n, 3): ω_j (relative to Σ_B)
    a: np.ndarray | None  # (n, 3): link CoM accelerations (needs q̈)
    wd: np.ndarray | None  # (n, 3): link angular accelerations (needs q̈)
    r_oc: np.ndarray
    r_oc_dot: np.ndarray
    r_oc_ddot: np.ndarray | None
    I_man: np.ndarray
    I_man_dot: np.ndarray
    L_man: np.ndarray
    L_man_dot: np.ndarray | None
    extra: dict = field(default_factory=dict)


class RefModel:
    """The platform as far as eq14-eq21 need it."""

    def __init__(
        self,
        mass_uav: float,
        base_position,
        base_rotation,
        links: Sequence[RefLink],
        gravity: float = 9.81,
    ):
        self.mass_uav = float(mass_uav)
        self.gravity = float(gravity)
        self.base = homogeneous(np.asarray(base_rotation, float), np.asarray(base_position, float))
        self.links = list(links)
        self.n = len(self.links)
        self.masses = np.array([lk.mass for lk in self.links])
        self.mass_arm = float(self.masses.sum())
        self.mass_total = self.mass_uav + self.mass_arm

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RefModel:
        """Build from a dict with the model-file (TOML) schema."""
        arm = data["arm"]
        links = [
            RefLink(
                a=float(lk["dh"]["a"]),
                alpha=float(lk["dh"]["alpha"]),
                d=float(lk["dh"]["d"]),
                theta_offset=float(lk["dh"].get("theta_offset", 0.0)),
                mass=float(lk["mass"]),
                com=np.asarray(lk["com"], float),
                inertia=np.asarray(lk["inertia"], float),
            )
            for lk in arm["links"]
        ]
        return cls(
            data["uav"]["mass"],
            arm["base_position"],
            arm["base_rotation"],
            links,
            data.get("gravity", 9.81),
        )

    # ---- kinematics -------------------------------------------------------
    def frames(self, q: Sequence[float]) -> list[np.ndarray]:
        """^B T_j for j = 0..n (T_0 is the base pose)."""
        ts = [self.base]
        for lk, qj in zip(self.links, q, strict=True):
            ts.append(ts[-1] @ dh_transform(qj + lk.theta_offset, lk.d, lk.a, lk.alpha))
        return ts

    def state(self, q, qd, qdd=None) -> RefState:
        q = np.asarray(q, float)
        qd = np.asarray(qd, float)
        n = self.n
        ts = self.frames(q)
        o = np.array([t[:3, 3] for t in ts])  # o_0..o_n
        rot = np.array([t[:3, :3] for t in ts])
        z = rot[:, :, 2]  # z_0..z_n; joint k (1-based) turns about z_{k-1}
        coms = np.array([o[j + 1] + rot[j + 1] @ self.links[j].com for j in range(n)])

        # angular velocity of frame i (i = 0..n) relative to Σ_B and velocity of o_i
        w_frame = np.zeros((n + 1, 3))
        v_origin = np.zeros((n + 1, 3))
        for i in range(1, n + 1):
            w_frame[i] = sum((z[k] * qd[k] for k in range(i)), np.zeros(3))
            v_origin[i] = sum((np.cross(z[k], o[i] - o[k]) * qd[k] for k in range(i)), np.zeros(3))
        zdot = np.array([np.cross(w_frame[k], z[k]) for k in range(n + 1)])

        jac = np.zeros((n, 6, n))
        jdq = np.zeros((n, 6))
        for j in range(n):  # link j+1 (0-based j), joints k = 0..j
            p = coms[j]
            for k in range(j + 1):
                jac[j, :3, k] = np.cross(z[k], p - o[k])
                jac[j, 3:, k] = z[k]
        v = np.einsum("jrk,k->jr", jac[:, :3, :], qd)
        w = np.einsum("jrk,k->jr", jac[:, 3:, :], qd)
        for j in range(n):
            p = coms[j]
            for k in range(j + 1):
                col_lin_dot = np.cross(zdot[k], p - o[k]) + np.cross(z[k], v[j] - v_origin[k])
                jdq[j, :3] += col_lin_dot * qd[k]
                jdq[j, 3:] += zdot[k] * qd[k]

        m = self.masses
        ms = self.mass_total
        r_oc = (m[:, None] * coms).sum(0) / ms
        r_oc_dot = (m[:, None] * v).sum(0) / ms

        eye = np.eye(3)
        i_man = np.zeros((3, 3))
        i_man_dot = np.zeros((3, 3))
        l_man = np.zeros(3)
        world_inertia = []
        for j, lk in enumerate(self.links):
            r = rot[j + 1]
            ij = r @ lk.inertia @ r.T
            world_inertia.append(ij)
            p, vj, wj = coms[j], v[j], w[j]
            i_man += ij + lk.mass * (p @ p * eye - np.outer(p, p))
            i_man_dot += skew(wj) @ ij - ij @ skew(wj)
            i_man_dot += lk.mass * (2.0 * (p @ vj) * eye - np.outer(vj, p) - np.outer(p, vj))
            l_man += lk.mass * np.cross(p, vj) + ij @ wj

        a = wd = r_oc_ddot = l_man_dot = None
        if qdd is not None:
            qdd = np.asarray(qdd, float)
            acc = np.einsum("jrk,k->jr", jac, qdd) + jdq
            a, wd = acc[:, :3], acc[:, 3:]
            r_oc_ddot = (m[:, None] * a).sum(0) / ms
            l_man_dot = np.zeros(3)
            for j, lk in enumerate(self.links):
                ij = world_inertia[j]
                # d/dt (m p × v) = m p × a;  d/dt (R I Rᵀ ω) = ω × (R I Rᵀ ω) + R I Rᵀ ω̇
                l_man_dot += lk.mass * np.cross(coms[j], a[j])
                l_man_dot += np.cross(w[j], ij @ w[j]) + ij @ wd[j]

        return RefState(
            origins=o,
            rotations=rot,
            coms=coms,
            jacobians=jac,
            jdot_qd=jdq,
            v=v,
            w=w,
            a=a,
            wd=wd,
            r_oc=r_oc,
            r_oc_dot=r_oc_dot,
            r_oc_ddot=r_oc_ddot,
            I_man=i_man,
            I_man_dot=i_man_dot,
            L_man=l_man,
            L_man_dot=l_man_dot,
            extra={"world_inertia": np.array(world_inertia)},
        )

    # ---- disturbance ------------------------------------------------------
    def disturbance(
        self, q, qd, qdd, euler, body_rate, body_rate_dot, v_dot, exact: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """eq20 (F_dis, NED) and eq21 (τ_dis, Σ_B), approximate (eq9) or exact."""
        s = self.state(q, qd, qdd)
        r = euler_zyx(euler)
        w = np.asarray(body_rate, float)
        wd = np.asarray(body_rate_dot, float)
        vd = np.asarray(v_dot, float)
        ms, mm = self.mass_total, self.mass_arm
        roc, rocd, rocdd = s.r_oc, s.r_oc_dot, s.r_oc_ddot
        f_dis = (
            -ms
            * r
            @ (np.cross(w, np.cross(w, roc)) + np.cross(wd, roc) + 2.0 * np.cross(w, rocd) + rocdd)
        )
        tau = (
            -s.I_man @ wd
            - np.cross(w, s.I_man @ w)
            - s.I_man_dot @ w
            + ms * np.cross(roc, r.T @ (self.gravity * E3 - vd))
        )
        if exact:
            tau = tau - np.cross(w, s.L_man) - s.L_man_dot
        else:
            k = ms * ms / mm
            tau = tau - k * np.cross(roc, rocdd) - k * np.cross(w, np.cross(roc, rocd))
        return f_dis, tau

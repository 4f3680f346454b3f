"""The platform read from a URDF: the UAV's rigid body and the arm as a chain of
general joints, with an independent numpy forward kinematics.

General joint j (docs/platforms.md#urdf): a fixed placement ``(R_j, t_j)``,
expressed in joint frame j−1 (in Σ_B for j = 1), followed by a revolute
rotation ``Rz(q_j)`` about the local z, so ``^B T_j(q) = ^B T_{j−1}(q) P_j Rz(q_j)``.
Link j's mass, CoM and inertia about its CoM are in joint frame j.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

Mat = npt.NDArray[np.float64]


@dataclass(frozen=True)
class UrdfLink:
    """One moving link: the joint that moves it, its placement (joint frame j in
    frame j−1), and the rigid body it carries (the URDF child link and every
    link fixed to it), in joint frame j: mass (kg), CoM (m), inertia about the
    CoM (kg m²). ``lower``/``upper``: the URDF limits (rad; ±inf if continuous)."""

    joint: str
    urdf_links: tuple[str, ...]
    rotation: Mat  # (3, 3)
    translation: Mat  # (3,)
    mass: float
    com: Mat  # (3,)
    inertia: Mat  # (3, 3)
    lower: float
    upper: float


@dataclass(frozen=True)
class UrdfPlatform:
    """A URDF read by :func:`aerman.urdf.read_urdf`.

    ``uav_mass``, ``uav_inertia``: m_b (kg) and I_b (kg m², about O, in Σ_B)
    of the UAV's rigid body, the links in ``uav_links``. ``origin_in_base_link``:
    O in the base link's URDF frame (m); Σ_B's axes are the base link's with y
    and z negated. ``dropped_joints``: moving joints whose whole subtree is
    massless, left out (they do not change the dynamics).
    """

    name: str
    file: str
    base_link: str
    uav_mass: float
    uav_inertia: Mat  # (3, 3)
    uav_links: tuple[str, ...]
    origin_in_base_link: Mat  # (3,)
    links: tuple[UrdfLink, ...]
    dropped_joints: tuple[str, ...]

    @property
    def joint_names(self) -> list[str]:
        """The moving joints, base to tip; q_j turns joint j."""
        return [lk.joint for lk in self.links]

    @property
    def n(self) -> int:
        """The number of moving joints."""
        return len(self.links)

    @property
    def mass_arm(self) -> float:
        """m_man, kg."""
        return float(sum(lk.mass for lk in self.links))

    @property
    def mass_total(self) -> float:
        """m_s = m_b + m_man, kg."""
        return self.uav_mass + self.mass_arm

    def to_model_dict(self) -> dict[str, Any]:
        """The ``name``, ``[uav]`` and ``[arm]`` tables of a model file with
        general joints (``placement = { rotation, translation }`` per link); the
        ``[rotors]`` table is not in a URDF and must be added."""
        return {
            "name": self.name,
            "uav": {"mass": self.uav_mass, "inertia": self.uav_inertia.tolist()},
            "arm": {
                "links": [
                    {
                        "placement": {
                            "rotation": lk.rotation.tolist(),
                            "translation": lk.translation.tolist(),
                        },
                        "mass": lk.mass,
                        "com": lk.com.tolist(),
                        "inertia": lk.inertia.tolist(),
                    }
                    for lk in self.links
                ]
            },
        }

    # --- forward kinematics (numpy, independent of the core) ----------------

    def _q(self, q: npt.ArrayLike) -> Mat:
        qa = np.asarray(q, dtype=np.float64)
        if qa.shape != (self.n,):
            raise ValueError(f"q: expected shape ({self.n},), got {qa.shape}")
        if not np.all(np.isfinite(qa)):
            raise ValueError("q: not finite")
        return qa

    def joint_frames(self, q: npt.ArrayLike) -> list[tuple[Mat, Mat]]:
        """``(^B R_j, ^B o_j)`` of each joint frame after its rotation, in Σ_B (m)."""
        qa = self._q(q)
        rot, pos = np.eye(3), np.zeros(3)
        out = []
        for lk, qj in zip(self.links, qa, strict=True):
            c, s = np.cos(qj), np.sin(qj)
            rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            pos = pos + rot @ lk.translation
            rot = rot @ lk.rotation @ rz
            out.append((rot, pos))
        return out

    def link_coms(self, q: npt.ArrayLike) -> Mat:
        """``^B p_cj`` (n, 3): each link's CoM in Σ_B, m (the joint origin for a
        massless link)."""
        frames = self.joint_frames(q)
        return np.array([o + r @ lk.com for (r, o), lk in zip(frames, self.links, strict=True)])

    def com_jacobians(self, q: npt.ArrayLike) -> Mat:
        """(n, 6, n): for link j, ``ṗ_cj = J[j, :3] q̇`` (Σ_B, m/s) and its angular
        velocity ``ω_j = J[j, 3:] q̇`` (Σ_B, rad/s), the UAV held still."""
        frames = self.joint_frames(q)
        coms = self.link_coms(q)
        jac = np.zeros((self.n, 6, self.n))
        for j in range(self.n):
            for k in range(j + 1):
                z, o = frames[k][0][:, 2], frames[k][1]
                jac[j, :3, k] = np.cross(z, coms[j] - o)
                jac[j, 3:, k] = z
        return jac

    def r_oc(self, q: npt.ArrayLike) -> Mat:
        """r_oc (3,): the system CoM from O, Σ_B, m (``Σ m_j p_cj / m_s``)."""
        coms = self.link_coms(q)
        m = np.array([lk.mass for lk in self.links])
        return np.asarray(m @ coms / self.mass_total, dtype=np.float64).reshape(3)

    def inertia_arm(self, q: npt.ArrayLike) -> Mat:
        """I_man (3, 3): the arm's inertia about O, Σ_B, kg m²
        (``Σ R_j I_j R_jᵀ + m_j (|p_cj|² 1 − p_cj p_cjᵀ)``)."""
        frames = self.joint_frames(q)
        coms = self.link_coms(q)
        total = np.zeros((3, 3))
        for (r, _), p, lk in zip(frames, coms, self.links, strict=True):
            total += r @ lk.inertia @ r.T + lk.mass * (p @ p * np.eye(3) - np.outer(p, p))
        return total

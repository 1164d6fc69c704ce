"""States and results between MuJoCo's coordinates and robosym's, for a mechanism read from
an MJCF file by :mod:`robosym.loaders.mjcf` (the mapping is documented there): MuJoCo's qpos
w x y z quaternion → x y z w, a free joint's world-frame linear velocity → the base frame,
and MuJoCo's mass matrix and forces TᵀHT, Tᵀf.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from robosym.loaders.mjcf import FREE, _plan, quat_matrix


@dataclass(frozen=True)
class Coordinates:
    """Where robosym's coordinates sit in MuJoCo's state, for a mechanism read from the same
    compiled model: ``qpos`` (MuJoCo's qpos index of each entry of robosym's q, the base
    quaternion reordered to x, y, z, w), ``dofs`` (MuJoCo's dof of each generalized velocity),
    ``floating`` (the first six are a free joint's)."""

    qpos: tuple[int, ...]
    dofs: tuple[int, ...]
    floating: bool

    @staticmethod
    def of(model: Any) -> Coordinates:
        plan = _plan(model)
        qpos: list[int] = []
        dofs: list[int] = []
        if plan.free is not None:
            a, d = int(model.jnt_qposadr[plan.free]), int(model.jnt_dofadr[plan.free])
            qpos += [a, a + 1, a + 2, a + 4, a + 5, a + 6, a + 3]
            dofs += list(range(d, d + 6))
        for j in range(model.njnt):
            if int(model.jnt_bodyid[j]) in plan.kept and int(model.jnt_type[j]) != FREE:
                qpos.append(int(model.jnt_qposadr[j]))
                dofs.append(int(model.jnt_dofadr[j]))
        return Coordinates(tuple(qpos), tuple(dofs), plan.free is not None)

    def rotation(self, qpos: np.ndarray) -> np.ndarray:
        """R = world←base of a floating base (identity for a fixed base)."""
        if not self.floating:
            return np.eye(3)
        a = self.qpos[6]
        return quat_matrix(np.asarray(qpos)[a:a + 4])

    def q(self, qpos: np.ndarray) -> np.ndarray:
        """robosym's q from MuJoCo's qpos (the quaternion normalized)."""
        q = np.asarray(qpos, dtype=float)[list(self.qpos)]
        if self.floating:
            q[3:7] /= np.linalg.norm(q[3:7])
        return q

    def v(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """robosym's v from MuJoCo's qvel (the base linear velocity into the base frame)."""
        v = np.asarray(qvel, dtype=float)[list(self.dofs)]
        if self.floating:
            v[0:3] = self.rotation(qpos).T @ v[0:3]
        return v

    def vd(self, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
        """robosym's v̇ from MuJoCo's qacc: v̇[0:3] = Rᵀ·qacc[0:3] − ω × v[0:3]."""
        a = np.asarray(qacc, dtype=float)[list(self.dofs)]
        if self.floating:
            v = self.v(qpos, qvel)
            a[0:3] = self.rotation(qpos).T @ a[0:3] - np.cross(v[3:6], v[0:3])
        return a

    def transform(self, qpos: np.ndarray) -> np.ndarray:
        """T with v = T·qvel[dofs]: diag(Rᵀ, 1, …)."""
        T = np.eye(len(self.dofs))
        if self.floating:
            T[0:3, 0:3] = self.rotation(qpos).T
        return T

    def mass_matrix(self, qpos: np.ndarray, H: np.ndarray) -> np.ndarray:
        """MuJoCo's mass matrix (rows and columns ``dofs``) from robosym's H: TᵀHT."""
        T = self.transform(qpos)
        M: np.ndarray = T.T @ np.asarray(H) @ T
        return M

    def force(self, qpos: np.ndarray, f: np.ndarray) -> np.ndarray:
        """A generalized force of robosym's in MuJoCo's coordinates: Tᵀf."""
        out: np.ndarray = self.transform(qpos).T @ np.asarray(f)
        return out

    def bias(self, qpos: np.ndarray, qvel: np.ndarray, H: np.ndarray, V: np.ndarray,
             G: np.ndarray) -> np.ndarray:
        """MuJoCo's ``qfrc_bias`` (at qacc = 0) from robosym's H, V = q̇ᵀCq̇ and G at the same
        state: Tᵀ(V + G + H·c), c = (−ω × v[0:3], 0, …)."""
        c = np.zeros(len(self.dofs))
        if self.floating:
            v = self.v(qpos, qvel)
            c[0:3] = -np.cross(v[3:6], v[0:3])
        return self.force(qpos, np.asarray(V) + np.asarray(G) + np.asarray(H) @ c)

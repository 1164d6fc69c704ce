"""Geometry and validation shared by the document and URDF loaders.

A *pose* here is a pair ``(R, p)``: a numeric, snapped 3×3 rotation and a translation of three
:class:`~robosym.core.mechanism.Lin` values.  Composition is the usual
``(R1, p1)·(R2, p2) = (R1 R2, R1 p2 + p1)``; translations composed through numeric rotations
stay linear in the parameters.

Elementary rotations follow the right-hand rule: ``Rz(t) = [[c, -s, 0], [s, c, 0], [0, 0, 1]]``;
URDF's roll-pitch-yaw is ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

Checks on inertial data (applied to nominal values when a quantity is symbolic): mass ≥ 0;
inertia tensor symmetric and positive semi-definite.  A tensor that is positive semi-definite
only up to round-off (smallest eigenvalue λmin < 0 but λmin ≥ −1e-6 λmax or λmin ≥ −1e-9
kg m², as in published URDFs) is loaded as given with a warning, as Pinocchio loads it; a
clearly indefinite one is refused, unless the caller accepts it (``--accept-invalid-inertia``:
the loaders then collect every such tensor and warn once, :func:`invalid_inertia_warning`).
Triangle inequalities of the principal moments (Ixx + Iyy ≥ Izz, ...) are only warned about,
because the published PUMA 560 data break them.
A joint whose subtree carries structurally no mass (prismatic) or no mass and no inertia
(revolute) gives a structurally zero row of H: warned about by :func:`structural_warnings`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from robosym.core.mechanism import Lin, Mechanism, lin_matvec, snap_array
from robosym.core.numeric import FloatVector, skew
from robosym.errors import InputError

MAX_LINKS = 1000
MAX_BYTES = 10 * 1024 * 1024
MAX_ABS = 1e12
# Relative tolerance for symmetry and triangle inequalities.
INERTIA_TOLERANCE = 1e-9
# A negative smallest eigenvalue within this fraction of max(largest, 1 kg m²) is float noise
# (icub's 1e-18 kg m² tensors): silent.
EIGEN_NOISE = 1e-12
# Positive semi-definite up to round-off (loaded with a warning): relative and absolute bounds.
EIGEN_ROUNDOFF_RELATIVE = 1e-6
EIGEN_ROUNDOFF_ABSOLUTE = 1e-9

LinVec = tuple[Lin, Lin, Lin]
LinTensor = tuple[tuple[Lin, Lin, Lin], tuple[Lin, Lin, Lin], tuple[Lin, Lin, Lin]]
Pose = tuple[np.ndarray, LinVec]

ZERO_VEC: LinVec = (Lin(), Lin(), Lin())


def rot_x(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return snap_array(np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]))


def rot_y(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return snap_array(np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]))


def rot_z(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return snap_array(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]))


def rpy_matrix(rpy: FloatVector) -> np.ndarray:
    """URDF roll-pitch-yaw: Rz(yaw)·Ry(pitch)·Rx(roll)."""
    r, p, y = (float(v) for v in rpy)
    return snap_array(rot_z(y) @ rot_y(p) @ rot_x(r))


def axis_angle_matrix(axis: np.ndarray, t: float) -> np.ndarray:
    """Rotation by ``t`` about the unit vector ``axis`` (Rodrigues)."""
    K = skew(np.asarray(axis, dtype=float))
    return snap_array(np.eye(3) + math.sin(t) * K + (1.0 - math.cos(t)) * (K @ K))


def unit_axis(values: FloatVector, where: str) -> np.ndarray:
    """Normalize a joint axis; a zero axis is refused."""
    v = np.asarray(values, dtype=float)
    norm = float(np.linalg.norm(v))
    if not norm > 1e-9:
        raise InputError(f"{where}: joint axis {list(map(float, v))} has zero length")
    return snap_array(v / norm)


def vec_add(a: Sequence[Lin], b: Sequence[Lin]) -> LinVec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def rotation(R: np.ndarray) -> Pose:
    return (snap_array(R), ZERO_VEC)


def translation(p: Sequence[Lin]) -> Pose:
    return (np.eye(3), (p[0], p[1], p[2]))


def compose(*poses: Pose) -> Pose:
    """Product of poses, left to right."""
    R = np.eye(3)
    p: LinVec = ZERO_VEC
    for R2, p2 in poses:
        p = vec_add(lin_matvec(R, p2), p)
        R = snap_array(R @ R2)
    return (R, p)


def tensor3(rows: Sequence[Sequence[Lin]]) -> LinTensor:
    """A 3×3 nested sequence of Lin as a :data:`LinTensor` (ValueError if not 3×3)."""
    (a, b, c), (d, e, f), (g, h, i) = rows
    return ((a, b, c), (d, e, f), (g, h, i))


def numeric_tensor(I: np.ndarray) -> LinTensor:
    return tensor3([[Lin.of(float(I[i, j])) for j in range(3)] for i in range(3)])


def check_finite(x: float, where: str) -> float:
    """Refuse NaN, infinities and absurd magnitudes."""
    if not math.isfinite(x):
        raise InputError(f"{where}: {x} is not a finite number")
    if abs(x) > MAX_ABS:
        raise InputError(f"{where}: |{x:g}| exceeds the limit {MAX_ABS:g}")
    return x


def check_mass(m: float, where: str) -> None:
    if m < 0.0:
        raise InputError(f"{where}: mass {m:g} is negative")


ACCEPT_OPTION = "--accept-invalid-inertia"


def check_inertia(I: np.ndarray, where: str, invalid: list[str] | None = None) -> list[str]:
    """Refuse a non-symmetric or indefinite tensor; return triangle-inequality warnings.
    ``invalid`` (the caller accepts indefinite tensors): an indefinite tensor is appended to
    it, to be loaded as given, instead of refused (and not checked further)."""
    scale = max(1.0, float(np.max(np.abs(I))))
    tol = INERTIA_TOLERANCE * scale
    if float(np.max(np.abs(I - I.T))) > tol:
        raise InputError(f"{where}: inertia tensor {I.tolist()} is not symmetric")
    eig = np.linalg.eigvalsh(0.5 * (I + I.T))
    low, high = float(eig[0]), float(eig[-1])
    warnings = []
    if low < -EIGEN_NOISE * max(high, 1.0):
        if low >= -EIGEN_ROUNDOFF_RELATIVE * max(high, 0.0) or low >= -EIGEN_ROUNDOFF_ABSOLUTE:
            warnings.append(
                f"{where}: inertia tensor is positive semi-definite only up to round-off "
                f"(smallest eigenvalue {low:.6g}, largest {high:.6g}); loaded as given"
            )
        elif invalid is not None:
            invalid.append(f"{where} (smallest eigenvalue {low:.6g}, largest {high:.6g})")
            return warnings
        else:
            raise InputError(
                f"{where}: inertia tensor is not positive semi-definite "
                f"(smallest eigenvalue {low:.6g}, largest {high:.6g}); {ACCEPT_OPTION} "
                "loads it as given, as Pinocchio does"
            )
    a, b, c = (float(e) for e in eig)
    if a + b < c - tol:
        warnings.append(
            f"{where}: principal moments {a:.6g}, {b:.6g}, {c:.6g} violate the triangle "
            "inequality (not physically consistent)"
        )
    return warnings


def invalid_inertia_warning(invalid: Sequence[str]) -> list[str]:
    """The one warning line on the indefinite inertia tensors loaded as given (none: no
    line)."""
    if not invalid:
        return []
    shown = "; ".join(invalid[:3]) + (f"; and {len(invalid) - 3} more" if len(invalid) > 3
                                      else "")
    k = len(invalid)
    return [f"{k} inertia tensor{'s are' if k > 1 else ' is'} not positive semi-definite, "
            f"loaded as given ({ACCEPT_OPTION}; Pinocchio loads {'them' if k > 1 else 'it'} "
            f"too, but no physical body has {'them' if k > 1 else 'it'}): {shown}"]


def _subtree_masses(mech: Mechanism) -> list[tuple[bool, bool]]:
    """Per body: (subtree has structurally nonzero mass, ... nonzero inertia tensor)."""
    out = [(not b.mass.is_zero, any(not x.is_zero for row in b.inertia for x in row))
           for b in mech.bodies]
    for i in range(mech.n - 1, -1, -1):  # parents come before children
        p = mech.bodies[i].parent
        if p >= 0:
            out[p] = (out[p][0] or out[i][0], out[p][1] or out[i][1])
    return out


def structural_warnings(mech: Mechanism) -> list[str]:
    """Joints whose row of H is structurally zero: a prismatic joint whose subtree has no mass,
    a revolute joint whose subtree has no mass and no inertia (joints numbered from 1)."""
    warnings = []
    for i, (b, (mass, inertia)) in enumerate(zip(mech.bodies, _subtree_masses(mech), strict=True)):
        if not mass and (b.joint_kind == "prismatic" or not inertia):
            what = "zero mass" if b.joint_kind == "prismatic" else "zero mass and zero inertia"
            warnings.append(
                f"H is structurally singular: joint {i + 1} ({b.joint_name!r}) moves no mass "
                f"(its subtree has {what})"
            )
    return warnings

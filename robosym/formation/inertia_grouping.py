"""Khalil's grouping of the inertial parameters into the antecedent link (numeric mechanisms).

Pure module (NumPy).  A link j carries (m, h = m·c, J about its origin Oⱼ, in its axes).
Part of it never depends on qⱼ and q̇ⱼ, so it can be carried by the parent p instead without
changing the Lagrangian, hence without changing any torque, H, C, Cm, G or P:

* revolute about z: the pseudo-body (m, (0, 0, h_z), J_yy·diag(1, 1, 0)).  With
  ω = ωₚ + q̇ z and v(Oⱼ) fixed by the parent, its kinetic energy ½m|v|² + v·(ω × h_z z) +
  ½J_yy(|ω|² − (z·ω)²) and its potential energy involve ωₚ only.  Link j keeps m = 0,
  h = (h_x, h_y, 0), J_xx − J_yy, J_yy = 0 (Khalil's XXR = XX − YY; YY, MZ, M to the
  antecedent);
* prismatic along z: the pseudo-body (0, 0, J) (its ω is the parent's): link j keeps
  (m, h, 0).

The pseudo-body is taken to the parent's axes by the joint's constant origin rotation R_o
(R_o R_z(q) for a revolute joint: the pseudo-body is symmetric about z) and to the parent's
origin by J′ = J + m(|r|²1 − r rᵀ) + 2(r·h)1 − r hᵀ − h rᵀ, h′ = h + m r (r = Oⱼ in p).
Links are grouped from the leaves to the root, so what a link receives is grouped on.  What
reaches a fixed base moves with it and is dropped; a floating base keeps it.

Only exact numbers are grouped: :func:`grouped_inertia` returns None unless every body's
(and a floating base's) inertial data and origin are numeric and every joint axis is z (the
customised frames of :mod:`robosym.formation.link_frames`); symbolic inertia (identification) is
never grouped.  The zeros it makes are what the formation saves: m v̇, h_z and J_yy terms of every
revolute link.
"""

from __future__ import annotations

import numpy as np

from robosym.core.mechanism import Base, Body, Lin, Mechanism, snap

Inertia = tuple[float, np.ndarray, np.ndarray]  # m, h (3), J about the origin (3×3)
_CACHE: dict[int, tuple[Mechanism, dict[int, Inertia] | None]] = {}
_CACHE_SIZE = 8


def _numeric(values: list[Lin]) -> bool:
    return all(v.is_numeric for v in values)


def _standard(body: Body | Base) -> Inertia | None:
    """(m, h, J_O) of a body whose inertial data are numbers, else None."""
    values = [body.mass, *body.com, *(x for row in body.inertia for x in row)]
    if not _numeric(values):
        return None
    m = body.mass.const
    c = np.array([x.const for x in body.com])
    Ic = np.array([[x.const for x in row] for row in body.inertia])
    return m, m * c, Ic + m * (float(c @ c) * np.eye(3) - np.outer(c, c))


def shift(inertia: Inertia, R: np.ndarray, r: np.ndarray) -> Inertia:
    """A body's (m, h, J) in axes rotated by R and about the point −r of the new axes
    (i.e. the body's origin is at r)."""
    m, h, J = inertia
    h1 = R @ h
    J1 = R @ J @ R.T
    J2 = (J1 + m * (float(r @ r) * np.eye(3) - np.outer(r, r))
          + 2.0 * float(r @ h1) * np.eye(3) - np.outer(r, h1) - np.outer(h1, r))
    return m, h1 + m * r, J2


def group(mech: Mechanism) -> dict[int, Inertia] | None:
    """The grouped (m, h, J_O) of every body (key −1: a floating base), or None when the
    mechanism is not numeric with z axes (then nothing is grouped)."""
    z = np.array([0.0, 0.0, 1.0])
    out: dict[int, Inertia] = {}
    for i, body in enumerate(mech.bodies):
        std = _standard(body)
        if (std is None or not _numeric(list(body.origin_translation))
                or not np.array_equal(np.asarray(body.axis, dtype=float), z)
                or body.joint_kind not in ("revolute", "prismatic")):
            return None
        out[i] = std
    if mech.floating:
        base = _standard(mech.base) if mech.base is not None else None
        if base is None:
            return None
        out[-1] = base
    for i in reversed(range(mech.n)):
        body = mech.bodies[i]
        m, h, J = out[i]
        if body.joint_kind == "revolute":
            lam = float(J[1, 1])
            moved: Inertia = (m, np.array([0.0, 0.0, h[2]]), lam * np.diag([1.0, 1.0, 0.0]))
            kept: Inertia = (0.0, np.array([h[0], h[1], 0.0]),
                             J - lam * np.diag([1.0, 1.0, 0.0]))
        else:
            moved = (0.0, np.zeros(3), J)
            kept = (m, h, np.zeros((3, 3)))
        out[i] = kept
        p = body.parent
        if p < 0 and not mech.floating:
            continue  # fixed to the base: no torque depends on it
        r = np.array([x.const for x in body.origin_translation])
        mm, hm, Jm = shift(moved, np.asarray(body.origin_rotation, dtype=float), r)
        mp, hp, Jp = out[p]
        out[p] = (mp + mm, hp + hm, Jp + Jm)
    return {k: (_clean(m), np.vectorize(_clean)(h), np.vectorize(_clean)((J + J.T) / 2.0))
            for k, (m, h, J) in out.items()}


def _clean(x: float) -> float:
    """``x`` without the round-off of the sums that grouped it: snapped to 0 and ±1
    (:func:`robosym.core.mechanism.snap`), and to its 12 significant digits when they are within
    1e-13 of it relatively (the PUMA 560's 0.000299999999999995 → 0.0003; any other value is
    kept as computed), so that the printed constants carry no round-off noise."""
    x = snap(float(x))
    short = float(f"{x:.12g}")
    return short if abs(short - x) <= 1e-13 * abs(x) else x


def grouped_inertia(mech: Mechanism) -> dict[int, Inertia] | None:
    """:func:`group` of ``mech``, computed once per mechanism object."""
    hit = _CACHE.get(id(mech))
    if hit is not None and hit[0] is mech:
        return hit[1]
    table = group(mech)
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[id(mech)] = (mech, table)
    return table

"""Joint kinematics and body inertia as atoms of the graph builder (the data of formation).

Pure module.  Frames are the body frames of :mod:`robosym.core.mechanism`: the pose of body i in
its parent p is T(origin)·J(qᵢ).  :func:`joint_inputs` creates the type-2 inputs,
:func:`joint_kinematics` the rotation Q = ᵖRᵢ and origin r of every joint, and
:func:`body_inertia` the inertial data m, h = m·c and I_O = I_c + m(|c|²1 − c cᵀ) (about the
body origin), numeric or as type-1 parameters.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robosym.core import poly as P
from robosym.core.mechanism import Base, Body, Lin, Mechanism, snap_array
from robosym.core.numeric import skew
from robosym.errors import InputError
from robosym.formation.floating import RootInputs
from robosym.formation.graph_builder import GraphBuilder, Mat3, Poly, Vec3, cross_into, vnode
from robosym.formation.inertia_grouping import grouped_inertia
from robosym.formation.joint_rotation import Rotation, constant_rotation, revolute_z_rotation


@dataclass
class JointInputs:
    """Codes of the type-2 inputs: ``sc[i]`` = (S, C) of a revolute joint or q of a
    prismatic one; q̇, q̈ per joint; σ per constrained direction; ``root``: the inputs of a
    floating base (:mod:`robosym.formation.floating`), else None."""

    sc: list[tuple[int, int] | int]
    qd: list[int]
    qdd: list[int]
    sigma: list[int]
    root: RootInputs | None = None


def joint_inputs(b: GraphBuilder, mech: Mechanism) -> JointInputs:
    """S{i}, C{i} (revolute) or q{i} (prismatic), then qd{i}, qdd{i}, sigma{l}, in that order.
    Refuses unknown joint kinds and a parent listed after its child.  The input index is the
    position in q (offset 7 with a floating base) or in v (offset 6), the name counts it
    from 1."""
    sc: list[tuple[int, int] | int] = []
    oq, ov = mech.q_offset, mech.v_offset
    for i, body in enumerate(mech.bodies):
        x = oq + i
        if body.joint_kind == "revolute":
            sc.append((b.input("sin", x, f"S{x + 1}"), b.input("cos", x, f"C{x + 1}")))
        elif body.joint_kind == "prismatic":
            sc.append(b.input("q", x, f"q{x + 1}"))
        else:
            raise InputError(f"joint {body.joint_name!r}: unknown kind {body.joint_kind!r}")
        if body.parent >= i:
            raise InputError(f"body {body.name!r}: its parent must come before it")
    qd = [b.input("qd", ov + i, f"qd{ov + i + 1}") for i in range(mech.n)]
    qdd = [b.input("qdd", ov + i, f"qdd{ov + i + 1}") for i in range(mech.n)]
    sigma = [b.input("sigma", l, f"sigma{l + 1}") for l in range(mech.n_constraints)]
    return JointInputs(sc, qd, qdd, sigma)


@dataclass
class Kinematics:
    """Per body (0-based): Q = ᵖRᵢ (entries atoms), r = origin of i in p (atoms), axis, kind;
    ``rot``: the same Q as a product of cheap factors (:mod:`robosym.formation.joint_rotation`),
    which the recursive P and the CRBA apply instead of the dense entries."""

    Q: list[Mat3]
    r: list[Vec3]
    axis: list[np.ndarray]
    kind: list[str]
    params: dict[str, float]
    rot: list[Rotation]


def joint_kinematics(b: GraphBuilder, mech: Mechanism, sc: list[tuple[int, int] | int]
                     ) -> Kinematics:
    """Q = ᵖRᵢ and r (origin of i in its parent p, p's axes) of every body, as atoms.

    Revolute about the unit axis a, with K = [a]× and the origin rotation R_o:
        Q = R_o·(I + S·K + (1 − C)·K²) = (R_o + R_o K²) + S·R_o K − C·R_o K²,  r = t;
    prismatic along a:  Q = R_o,  r = t + R_o·a·qᵢ.  ``sc[i]`` holds the codes (S, C) or q.
    A revolute joint about z also gets Q = R_z(α) R_x(β) R_z(q + γ) (``rot``).
    """
    Qs: list[Mat3] = []
    rs: list[Vec3] = []
    rots: list[Rotation] = []
    z = np.array([0.0, 0.0, 1.0])
    params = mech.parameters
    for i, body in enumerate(mech.bodies):
        Ro = np.asarray(body.origin_rotation, dtype=float)
        a = np.asarray(body.axis, dtype=float)
        t = [b.lin(x, params) for x in body.origin_translation]
        if body.joint_kind == "revolute":
            S, C = sc[i]  # type: ignore[misc]
            K = skew(a)
            K2 = K @ K
            A0, AS, AC = (snap_array(Ro + Ro @ K2), snap_array(Ro @ K), snap_array(-(Ro @ K2)))
            rows = []
            for r in range(3):
                row = []
                for c in range(3):
                    e = P.const(A0[r, c])
                    P.add_term_into(e, (S,), float(AS[r, c]))
                    P.add_term_into(e, (C,), float(AC[r, c]))
                    row.append(b.node(e, f"R{i + 1}_{r + 1}{c + 1}"))
                rows.append(tuple(row))
            Qs.append(tuple(rows))  # type: ignore[arg-type]
            rots.append(revolute_z_rotation(b, Ro, S, C, str(i + 1))
                        if np.array_equal(a, z) else Rotation((Qs[-1],)))
            rs.append(tuple(b.node(t[r], f"r{i + 1}{'xyz'[r]}") for r in range(3)))  # type: ignore[arg-type]
        else:
            qv = sc[i]
            if not isinstance(qv, int):
                raise RuntimeError(f"joint {i + 1}: a prismatic joint has one input, q")
            Ra = snap_array(Ro @ a)
            Qs.append(tuple(tuple(P.const(Ro[r, c]) for c in range(3)) for r in range(3)))  # type: ignore[arg-type]
            rots.append(Rotation(constant_rotation(Ro)))
            comps = []
            for r in range(3):
                e = dict(t[r])
                P.add_term_into(e, (qv,), float(Ra[r]))
                comps.append(b.node(e, f"r{i + 1}{'xyz'[r]}"))
            rs.append(tuple(comps))  # type: ignore[arg-type]
    return Kinematics(Qs, rs, [np.asarray(x.axis, dtype=float) for x in mech.bodies],
                      [x.joint_kind for x in mech.bodies], dict(params), rots)


def wrench_to_parent(b: GraphBuilder, kin: Kinematics, c: int, f: Vec3, n: Vec3, name: str,
                     name_n: str | None = None) -> tuple[Vec3, list[Poly]]:
    """A wrench (f, n about c's origin, c's axes) of body c in its parent's frame:
    f′ = Q f (atoms, variables ``name``), n′ = Q n + r × f′ (raw), Q = ᵖR_c applied as the
    joint's turns (:class:`robosym.formation.joint_rotation.Rotation`), r = c's origin; ``name_n``
    names the variables of the turns of n (default ``name`` + "n")."""
    rot = kin.rot[c]
    fqn = vnode(b, rot.apply(b, f, f"{name}_", False), name)
    nq = rot.apply(b, n, f"{name_n or name + 'n'}_", False)
    cross_into(nq, kin.r[c], fqn)
    return fqn, nq


def inertial_polys(body: Body | Base, lin: Callable[[Lin], Poly]
                    ) -> tuple[Poly, list[Poly], list[list[Poly]]]:
    """m, h = m·c and I_O = I_c + m(|c|²1 − c cᵀ) as polynomials (``lin`` maps a Lin)."""
    m = lin(body.mass)
    c = [lin(x) for x in body.com]
    h = [P.mul(m, ci) for ci in c]
    cc = P.total(P.mul(ci, ci) for ci in c)
    I: list[list[Poly]] = [[{} for _ in range(3)] for _ in range(3)]
    for a in range(3):
        for bb in range(a, 3):
            e = dict(lin(body.inertia[a][bb]))
            if a == bb:
                P.mul_into(e, m, cc)
            P.mul_into(e, h[a], c[bb], -1.0)
            I[a][bb] = I[bb][a] = e
    return m, h, I


TENSOR_NAMES = {(0, 0): "XX", (0, 1): "XY", (0, 2): "XZ", (1, 1): "YY", (1, 2): "YZ", (2, 2): "ZZ"}


def body_inertia(b: GraphBuilder, mech: Mechanism, i: int, symbolic: bool
                  ) -> tuple[Poly, Vec3, Mat3]:
    """(m, h, I_O) of body i as atoms.  Symbolic: the ten type-1 parameters M{i}, MX{i},
    MY{i}, MZ{i}, XX{i}, XY{i}, XZ{i}, YY{i}, YZ{i}, ZZ{i} with their nominal values, every
    one of them even when its nominal value is 0, so the model is linear in all ten.
    i = −1: the floating base's root link (:mod:`robosym.formation.floating`), parameters m0,
    MX0, …"""
    body: Body | Base | None = mech.base if i < 0 else mech.bodies[i]
    if body is None:
        raise InputError("the base has no inertial data (the mechanism does not float)")
    params = mech.parameters
    if symbolic:
        # Nominal values from a scratch code space (negative codes): the mechanism's own
        # inertial parameters must not become graph variables.
        scratch = {name: -(k + 1) for k, name in enumerate(sorted(params))}
        values = {code: params[name] for name, code in scratch.items()}

        def lin(x: Lin) -> Poly:
            out = P.const(x.const)
            for name, k in x.terms:
                P.add_term_into(out, (scratch[name],), k)
            return out

        def atom(p: Poly, name: str) -> Poly:
            return P.var(b.parameter(f"{name}{i + 1}", P.evaluate(p, values), keep=True))

        m, h, I = inertial_polys(body, lin)
    else:
        grouped = grouped_inertia(mech)
        if grouped is not None:  # numbers: Khalil's grouping (robosym.formation.inertia_grouping)
            gm, gh, gJ = grouped[i]
            m, h = P.const(gm), [P.const(float(x)) for x in gh]
            I = [[P.const(float(gJ[r, c])) for c in range(3)] for r in range(3)]
        else:
            m, h, I = inertial_polys(body, lambda x: b.lin(x, params))

        def atom(p: Poly, name: str) -> Poly:
            return b.node(p, f"{name}{i + 1}")

    II: list[list[Poly]] = [[{} for _ in range(3)] for _ in range(3)]
    for (a, c), name in TENSOR_NAMES.items():
        II[a][c] = II[c][a] = atom(I[a][c], name)
    hh = (atom(h[0], "MX"), atom(h[1], "MY"), atom(h[2], "MZ"))
    return atom(m, "M"), hh, (tuple(II[0]), tuple(II[1]), tuple(II[2]))  # type: ignore[return-value]


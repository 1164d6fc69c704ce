"""Chain closure: the matrix B of P = … + B(q)σ, and numeric helpers for loop-consistent states.

Pure module.  For a cut joint between ``frame_a`` (on body a) and ``frame_b`` (on body b), the
relative motion is

    v_rel = v(O_b) − v_a(O_b)      (origin of frame_b minus the coincident point of body a)
    ω_rel = ω_b − ω_a

expressed in frame_a's axes.  Joint j contributes with χⱼ = [j on b's path] − [j on a's path]
(joints common to both paths cancel, so only the paths below the closest common ancestor c
are formed), with zⱼ its axis and oⱼ its origin:

    revolute:   v_rel += χⱼ zⱼ × (O_b − oⱼ) q̇ⱼ,   ω_rel += χⱼ zⱼ q̇ⱼ
    prismatic:  v_rel += χⱼ zⱼ q̇ⱼ

so J = ∂(v_rel, ω_rel)/∂q̇ restricted to :func:`~robosym.core.mechanism.constrained_directions`
(in that order, closures in order) and **B = Jᵀ** (n × n_constraints); σ are the reactions in
those directions of frame_a.  In the graph, rotations ᶜRₖ = ᶜRₚ·Qₖ and positions
ᶜpₖ = ᶜpₚ + ᶜRₚ·rₖ are formed in the frame of c, then projected on frame_a's axes.

The numeric side (loop residual, configuration completion, consistent velocities and
accelerations) is :mod:`robosym.formation.loop_closure` (``complete_configuration`` and
``loop_residual`` are re-exported here for :mod:`robosym.api`).
"""

from __future__ import annotations

import numpy as np

from robosym.core import poly as P
from robosym.core.mechanism import Mechanism, constrained_directions
from robosym.formation.graph_builder import GraphBuilder
from robosym.formation.kinematics import Kinematics
from robosym.formation.loop_closure import DIR_INDEX


# ---- symbolic: B into the calculating graph ----------------------------------------------
def form_closure_matrix(b: GraphBuilder, kin: Kinematics, mech: Mechanism
                        ) -> list[tuple[int, int, P.Poly]]:
    """The nonzero elements (i, l, polynomial) of B, formed into builder ``b``."""
    out: list[tuple[int, int, P.Poly]] = []
    col = 0
    for ci, cl in enumerate(mech.closures):
        dirs = constrained_directions(cl.kind)
        c, path_a, path_b = mech.closure_paths(cl)
        nm = f"L{ci + 1}"
        one = P.const(1.0)
        zero: P.Poly = {}
        ident = tuple(tuple(one if r == k else zero for k in range(3)) for r in range(3))
        R: dict[int, tuple[tuple[P.Poly, ...], ...]] = {c: ident}
        p: dict[int, tuple[P.Poly, ...]] = {c: (zero, zero, zero)}
        for k in path_a + path_b:
            if k in R:
                continue
            par = mech.bodies[k].parent
            Rp, Q = R[par], kin.Q[k]
            R[k] = tuple(tuple(b.node(P.total(P.mul(Rp[r][s], Q[s][t]) for s in range(3)),
                                      f"{nm}R{k + 1}_{r + 1}{t + 1}") for t in range(3))
                         for r in range(3))
            p[k] = tuple(b.node(P.add(p[par][r], P.total(P.mul(Rp[r][s], kin.r[k][s])
                                                         for s in range(3))),
                                f"{nm}p{k + 1}{'xyz'[r]}") for r in range(3))

        tb = [b.lin(x, kin.params) for x in cl.translation_b]
        Rb, pb = R[cl.body_b], p[cl.body_b]
        Ob = [P.add(pb[r], P.total(P.mul(Rb[r][s], tb[s]) for s in range(3))) for r in range(3)]
        Ra_body, rot_a = R[cl.body_a], np.asarray(cl.rotation_a, dtype=float)
        for j, s in [(j, -1.0) for j in path_a] + [(j, 1.0) for j in path_b]:
            par = mech.bodies[j].parent
            za = np.asarray(mech.bodies[j].origin_rotation, dtype=float) @ kin.axis[j]
            z = [b.node(P.total(P.scale(R[par][r][t], float(za[t])) for t in range(3)),
                        f"{nm}z{j + 1}{'xyz'[r]}") for r in range(3)]
            if kin.kind[j] == "revolute":
                d = [b.node(P.sub(Ob[r], p[j][r]), f"{nm}d{j + 1}{'xyz'[r]}") for r in range(3)]
                v = [P.scale(P.sub(P.mul(z[(r + 1) % 3], d[(r + 2) % 3]),
                                   P.mul(z[(r + 2) % 3], d[(r + 1) % 3])), s) for r in range(3)]
                w = [P.scale(z[r], s) for r in range(3)]
            else:
                v = [P.scale(z[r], s) for r in range(3)]
                w = [{}, {}, {}]
            # Into frame_a's axes: rot_aᵀ · ᶜR_{body a}ᵀ · (v, ω).
            vb = [b.node(P.total(P.mul(Ra_body[t][r], v[t]) for t in range(3)),
                         f"{nm}v{j + 1}{'xyz'[r]}") for r in range(3)]
            wb = [b.node(P.total(P.mul(Ra_body[t][r], w[t]) for t in range(3)),
                         f"{nm}w{j + 1}{'xyz'[r]}") for r in range(3)]
            six = [P.total(P.scale(src[t], float(rot_a[t, r])) for t in range(3))
                   for src in (vb, wb) for r in range(3)]
            for l, dname in enumerate(dirs):
                e = six[DIR_INDEX[dname]]
                if e:
                    out.append((j, col + l, e))
        col += len(dirs)
    return out

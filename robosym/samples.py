"""Sample mechanisms shared by tests, benchmarks and documentation.

Pure module.  ``random_mechanism`` draws serial chains and trees with general joint axes,
offsets, off-centre centres of mass and full, physically consistent inertia tensors
(I_c = R diag(Iₓ, I_y, I_z) Rᵀ with principal moments of a box, so the triangle inequality
holds); ``random_closed_chain`` adds a cut joint that is closed at a random configuration.
``planar_2r_symbolic``, ``four_bar`` and ``five_bar`` are the textbook mechanisms.
"""

from __future__ import annotations

import numpy as np

from robosym.core.mechanism import (
    Body,
    Closure,
    CutKind,
    JointKind,
    Lin,
    Mechanism,
    lin_vector,
    snap_array,
)

_Z = np.array([0.0, 0.0, 1.0])


def _lin3(v: np.ndarray) -> tuple[Lin, Lin, Lin]:
    return lin_vector([float(x) for x in v])


def _lin33(M: np.ndarray) -> tuple[tuple[Lin, Lin, Lin], tuple[Lin, Lin, Lin],
                                   tuple[Lin, Lin, Lin]]:
    r0, r1, r2 = (_lin3(row) for row in M)
    return (r0, r1, r2)


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    qv = rng.normal(size=4)
    w, x, y, z = qv / np.linalg.norm(qv)
    return snap_array(np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]))


def _random_inertia(rng: np.random.Generator, mass: float) -> np.ndarray:
    a, b, c = rng.uniform(0.05, 0.5, size=3)
    principal = mass / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    R = _random_rotation(rng)
    inertia: np.ndarray = R @ np.diag(principal) @ R.T
    return inertia


def _depth_first(parents: list[int]) -> list[int]:
    """The same tree renumbered depth-first (every subtree contiguous, as Pinocchio and the
    URDF loader order joints); returns the new parent list."""
    children: dict[int, list[int]] = {}
    for i, p in enumerate(parents):
        children.setdefault(p, []).append(i)
    order: list[int] = []
    stack = list(reversed(children.get(-1, [])))
    while stack:
        i = stack.pop()
        order.append(i)
        stack.extend(reversed(children.get(i, [])))
    new = {old: k for k, old in enumerate(order)}
    return [new[parents[old]] if parents[old] >= 0 else -1 for old in order]


def random_mechanism(seed: int, n: int, *, tree: bool,
                     prismatic_fraction: float = 0.3) -> Mechanism:
    """A random open chain of ``n`` bodies (tree if ``tree``, else serial), reproducible by seed."""
    rng = np.random.default_rng(seed)
    parents = _depth_first([int(rng.integers(-1, i)) if i > 0 else -1 for i in range(n)]
                           if tree else list(range(-1, n - 1)))
    bodies: list[Body] = []
    for i in range(n):
        parent = parents[i]
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        mass = float(rng.uniform(0.5, 5.0))
        kind: JointKind = "prismatic" if rng.random() < prismatic_fraction else "revolute"
        bodies.append(Body(
            name=f"link{i + 1}", joint_name=f"j{i + 1}", joint_kind=kind, parent=parent,
            origin_rotation=_random_rotation(rng),
            origin_translation=_lin3(rng.uniform(-0.5, 0.5, size=3)),
            axis=axis, mass=Lin(mass), com=_lin3(rng.uniform(-0.2, 0.2, size=3)),
            inertia=_lin33(_random_inertia(rng, mass)),
        ))
    g = np.array([0.0, 0.0, -9.81])
    return Mechanism(name=f"random{seed}_{n}{'t' if tree else 's'}", bodies=bodies, gravity=g)


def random_closed_chain(seed: int, n: int, kind: CutKind = "spherical", *, body_a: int = -1,
                        tree: bool = False) -> tuple[Mechanism, np.ndarray]:
    """A random chain with one cut joint between body ``body_a`` (-1: base) and the last body,
    placed so that the loop is closed at the returned configuration q0 (revolute joints only)."""
    from robosym.formation.loop_closure import (
        forward_kinematics,  # loop_closure does not import samples
    )

    mech = random_mechanism(seed, n, tree=tree, prismatic_fraction=0.0)
    rng = np.random.default_rng(seed + 1000)
    q0 = rng.uniform(-1.0, 1.0, size=n)
    Rs, ps = forward_kinematics(mech, q0)
    last = n - 1
    tb = rng.uniform(-0.3, 0.3, size=3)
    Rb_loc = _random_rotation(rng)
    Rb, Ob = Rs[last] @ Rb_loc, ps[last] + Rs[last] @ tb
    Ra_body, pa_body = (np.eye(3), np.zeros(3)) if body_a < 0 else (Rs[body_a], ps[body_a])
    mech.closures.append(Closure(
        name="cut", kind=kind, body_a=body_a, rotation_a=Ra_body.T @ Rb,
        translation_a=_lin3(Ra_body.T @ (Ob - pa_body)),
        body_b=last, rotation_b=Rb_loc, translation_b=_lin3(tb),
    ))
    return mech, q0


def _planar_body(name: str, parent: int, x: float | str | Lin, mass: float | str,
                 com_x: float | str, izz: float | str) -> Body:
    return Body(
        name=name, joint_name=f"j_{name}", joint_kind="revolute", parent=parent,
        origin_rotation=np.eye(3), origin_translation=lin_vector([x, 0.0, 0.0]), axis=_Z.copy(),
        mass=Lin.of(mass), com=lin_vector([com_x, 0.0, 0.0]),
        inertia=(lin_vector([0.0, 0.0, 0.0]), lin_vector([0.0, 0.0, 0.0]),
                 lin_vector([0.0, 0.0, izz])),
    )


def planar_2r_symbolic() -> Mechanism:
    """Planar 2R arm in the xy plane, gravity −9.81 along y, every parameter symbolic:
    lengths l1, l2, masses m1, m2, centres of mass c1, c2 along the links, inertias I1, I2
    about the centres of mass (gravity is numeric: Mechanism.gravity is a vector)."""
    params = {"l1": 0.8, "l2": 0.6, "m1": 3.0, "m2": 2.0, "c1": 0.35, "c2": 0.25,
              "I1": 0.2, "I2": 0.1}
    bodies = [_planar_body("link1", -1, 0.0, "m1", "c1", "I1"),
              _planar_body("link2", 0, "l1", "m2", "c2", "I2")]
    return Mechanism("planar_2r", bodies, gravity=np.array([0.0, -9.81, 0.0]), parameters=params)


def _revolute_cut(body_a: int, xa: float, body_b: int, xb: float) -> Closure:
    return Closure("cut", "revolute", body_a, np.eye(3), lin_vector([xa, 0.0, 0.0]),
                   body_b, np.eye(3), lin_vector([xb, 0.0, 0.0]))


def four_bar() -> Mechanism:
    """Planar four-bar: crank (body 1, at the base origin), coupler (body 2) and rocker
    (body 3, at (d, 0, 0)); a revolute cut joins the coupler's end to the rocker's end.
    One degree of freedom; gravity −9.81 along y."""
    l1, l2, l3, d = 0.3, 0.8, 0.6, 0.7
    bodies = [_planar_body("crank", -1, 0.0, 1.0, 0.15, 0.01),
              _planar_body("coupler", 0, l1, 2.0, 0.4, 0.1),
              _planar_body("rocker", -1, d, 1.5, 0.3, 0.05)]
    m = Mechanism("four_bar", bodies, gravity=np.array([0.0, -9.81, 0.0]))
    m.closures.append(_revolute_cut(1, l2, 2, l3))
    return m


def five_bar() -> Mechanism:
    """Planar five-bar: two 2R chains from base points (0,0) and (d,0) joined by a revolute
    cut at their ends.  Two degrees of freedom; gravity −9.81 along y."""
    d, la, lb = 0.4, 0.5, 0.7
    bodies = [_planar_body("a1", -1, 0.0, 1.0, 0.25, 0.02),
              _planar_body("a2", 0, la, 1.2, 0.35, 0.05),
              _planar_body("b1", -1, d, 1.0, 0.25, 0.02),
              _planar_body("b2", 2, la, 1.2, 0.35, 0.05)]
    m = Mechanism("five_bar", bodies, gravity=np.array([0.0, -9.81, 0.0]))
    m.closures.append(_revolute_cut(1, lb, 3, lb))
    return m


def puma560() -> Mechanism:
    """PUMA 560 (roboticstoolbox-python standard-DH parameters, no motor inertia/friction)
    in robosym body frames: body i origin = Tx(aᵢ₋₁)Rx(αᵢ₋₁)Tz(dᵢ), axis z; the DH data of
    link i (COM, inertia) are moved into the body frame by Fᵢ = Tx(aᵢ)Rx(αᵢ)."""
    d = [0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0]
    a = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0]
    alpha = [np.pi / 2, 0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, 0.0]
    m = [0.0, 17.4, 4.8, 0.82, 0.34, 0.09]
    r = [[0, 0, 0], [-0.3638, 0.006, 0.2275], [-0.0203, -0.0141, 0.070], [0, 0.019, 0],
         [0, 0, 0], [0, 0, 0.032]]
    inertia = [[0, 0.35, 0], [0.13, 0.524, 0.539], [0.066, 0.086, 0.0125],
               [1.8e-3, 1.3e-3, 1.8e-3], [0.3e-3, 0.4e-3, 0.3e-3], [0.15e-3, 0.15e-3, 0.04e-3]]

    def rx(t: float) -> np.ndarray:
        c, s = np.cos(t), np.sin(t)
        return snap_array(np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]]))

    bodies = []
    for i in range(6):
        a_prev, al_prev = (a[i - 1], alpha[i - 1]) if i > 0 else (0.0, 0.0)
        Rp = rx(al_prev)
        origin = np.array([a_prev, 0.0, 0.0]) + Rp @ np.array([0.0, 0.0, d[i]])
        RF, pF = rx(alpha[i]), np.array([a[i], 0.0, 0.0])
        com = pF + RF @ np.array(r[i], dtype=float)
        Ic = RF @ np.diag(inertia[i]) @ RF.T
        bodies.append(Body(
            name=f"link{i + 1}", joint_name=f"j{i + 1}", joint_kind="revolute",
            parent=i - 1, origin_rotation=Rp, origin_translation=_lin3(snap_array(origin)),
            axis=_Z.copy(), mass=Lin(m[i]), com=_lin3(snap_array(com)),
            inertia=_lin33(snap_array(Ic)),
        ))
    return Mechanism("puma560", bodies, gravity=np.array([0.0, 0.0, -9.81]))

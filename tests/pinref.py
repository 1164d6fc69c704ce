"""Pinocchio reference models built from robosym data, for numerical cross-checks.

``model_from_mechanism`` places joint ``i`` at ``SE3(origin_rotation, origin_translation)``
in its parent joint's frame, with a revolute/prismatic joint about/along ``axis``
(``JointModelRevoluteUnaligned`` / ``JointModelPrismaticUnaligned``), and appends the body's
inertia ``pin.Inertia(mass, com, inertia_about_com)`` in the joint frame.  Parameters are
replaced by their nominal values.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robosym.core.mechanism import Lin, Mechanism


def _values(v: tuple[Lin, ...], params: dict[str, float]) -> np.ndarray:
    return np.array([x.value(params) for x in v])


def model_from_mechanism(mech: Mechanism) -> pin.Model:
    """A ``pin.Model`` whose joint i is robosym's body i (joint ids are 1-based)."""
    p = mech.parameters
    model = pin.Model()
    model.name = mech.name
    model.gravity = pin.Motion(np.asarray(mech.gravity, dtype=float), np.zeros(3))
    for b in mech.bodies:
        placement = pin.SE3(
            np.asarray(b.origin_rotation, dtype=float), _values(b.origin_translation, p)
        )
        axis = np.asarray(b.axis, dtype=float)
        joint = (
            pin.JointModelRevoluteUnaligned(axis)
            if b.joint_kind == "revolute"
            else pin.JointModelPrismaticUnaligned(axis)
        )
        jid = model.addJoint(b.parent + 1, joint, placement, b.joint_name)
        inertia = np.array([[x.value(p) for x in row] for row in b.inertia])
        model.appendBodyToJoint(
            jid, pin.Inertia(b.mass.value(p), _values(b.com, p), inertia), pin.SE3.Identity()
        )
    return model


def closure_frames(mech: Mechanism) -> list[tuple[str, tuple[int, pin.SE3], tuple[int, pin.SE3]]]:
    """Each closure as (kind, (joint id, placement) of frame a, same for frame b)."""
    p = mech.parameters
    out = []
    for c in mech.closures:
        a = (c.body_a + 1, pin.SE3(np.asarray(c.rotation_a, float), _values(c.translation_a, p)))
        b = (c.body_b + 1, pin.SE3(np.asarray(c.rotation_b, float), _values(c.translation_b, p)))
        out.append((c.kind, a, b))
    return out


def pin_configuration(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration vector for joint coordinates ``q`` (one per joint): a
    continuous (unbounded revolute) joint has nq = 2, (cos q, sin q)."""
    out: list[float] = []
    for k, joint in enumerate(model.joints[1:]):
        qi = float(q[joint.idx_v])
        if joint.nq == 2 and joint.nv == 1:
            out.extend((np.cos(qi), np.sin(qi)))
        else:
            assert joint.nq == 1, f"joint {k + 1} has nq={joint.nq}"
            out.append(qi)
    return np.array(out)


def _urdf_joint_terms(path: str, mech: Mechanism) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(J, damping, friction): q̇_f = J q̇ (J of :func:`robosym.formation.mimic.jacobian`,
    identity without mimic joints) and the joints' damping and friction as Pinocchio's URDF
    parser reads them (the model without mimic, by joint name)."""
    from robosym.formation.mimic import jacobian

    full = pin.buildModelFromUrdf(path)
    J = np.zeros((mech.n, mech.n_coordinates))
    for i, row in enumerate(jacobian(mech)):
        for a, k in row:
            J[i, a] = k
    idx = [full.joints[full.getJointId(name)].idx_v for name in mech.joint_names]
    return J, np.asarray(full.damping)[idx], np.asarray(full.friction)[idx]


def urdf_damping(path: str, mech: Mechanism) -> np.ndarray:
    """Jᵀ diag(damping) J: ∂/∂q̇ of :func:`urdf_friction` away from q̇_f = 0 (the Coulomb
    term's sign is constant there), in the model's coordinates."""
    J, damping, _ = _urdf_joint_terms(path, mech)
    return J.T @ np.diag(damping) @ J


def urdf_friction(path: str, mech: Mechanism, qd: np.ndarray) -> np.ndarray:
    """Jᵀ(damping·q̇_f + friction·sign(q̇_f)) in the model's coordinates, q̇_f = J q̇
    (:func:`_urdf_joint_terms`)."""
    J, damping, friction = _urdf_joint_terms(path, mech)
    qdf = J @ qd
    return J.T @ (damping * qdf + friction * np.sign(qdf))


def constraint_model(mech: Mechanism, model: pin.Model) -> pin.RigidConstraintModel:
    (cl,) = mech.closures

    def placement(rot: np.ndarray, trans: tuple) -> pin.SE3:
        return pin.SE3(np.asarray(rot, dtype=float),
                       np.array([x.value(mech.parameters) for x in trans]))

    # A revolute cut of a planar loop is over-constrained in 6D; its point contact (3D)
    # is enough, and the 3D reactions lie in the range of the 5-column B.
    kind = pin.ContactType.CONTACT_6D if cl.kind == "rigid" else pin.ContactType.CONTACT_3D
    return pin.RigidConstraintModel(kind, model,
                                    cl.body_a + 1, placement(cl.rotation_a, cl.translation_a),
                                    cl.body_b + 1, placement(cl.rotation_b, cl.translation_b),
                                    pin.ReferenceFrame.LOCAL)


def constraint_dynamics(mech: Mechanism, model: pin.Model
                        ) -> tuple[pin.Data, pin.StdVec_RigidConstraintModel,
                                   pin.StdVec_RigidConstraintData]:
    """(data, constraint models, their data) of the loop closure, initialised for
    ``pin.constraintDynamics``."""
    data = model.createData()
    models = pin.StdVec_RigidConstraintModel()
    models.append(constraint_model(mech, model))
    datas = pin.StdVec_RigidConstraintData()
    datas.append(models[0].createData())
    pin.initConstraintDynamics(model, data, models, datas)
    return data, models, datas


def loop_model(mech: Mechanism, model: pin.Model) -> tuple[pin.Model, list[tuple[int, int, list[int]]]]:
    """A copy of ``model`` with the frames a and b of every closure, and per closure (frame a,
    frame b, the indices of its constrained directions in (v, ω))."""
    from robosym.core.mechanism import constrained_directions
    from robosym.formation.loop_closure import DIR_INDEX

    model = pin.Model(model)
    out = []
    for c, (kind, (ja, pa), (jb, pb)) in enumerate(closure_frames(mech)):
        fa = model.addFrame(pin.Frame(f"cut{c}_a", ja, pa, pin.FrameType.OP_FRAME))
        fb = model.addFrame(pin.Frame(f"cut{c}_b", jb, pb, pin.FrameType.OP_FRAME))
        out.append((fa, fb, [DIR_INDEX[d] for d in constrained_directions(kind)]))
    return model, out


def loop_jacobian_and_bias(model: pin.Model, data: pin.Data,
                           cuts: list[tuple[int, int, list[int]]], q: np.ndarray,
                           v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Bᵀ, γ) of robosym's closure formulation (:mod:`robosym.formation.closure`) at any
    state, loop closed or not, from Pinocchio's kinematics: the relative motion
    v_rel = v_b(O_b) − v_a(O_b), ω_rel = ω_b − ω_a in frame a's axes (Bᵀq̇), and
    γ = d(v_rel, ω_rel)/dt at q̈ = 0, from the classical accelerations of the frames."""
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, q)
    rows, bias = [], []
    for fa, fb, dirs in cuts:
        Ra = data.oMf[fa].rotation
        d = data.oMf[fb].translation - data.oMf[fa].translation
        Ja = pin.getFrameJacobian(model, data, fa, lwa)
        Jb = pin.getFrameJacobian(model, data, fb, lwa)
        va, vb = (pin.getFrameVelocity(model, data, f, lwa) for f in (fa, fb))
        aa, ab = (pin.getFrameClassicalAcceleration(model, data, f, lwa) for f in (fa, fb))
        wa = va.angular
        J = np.vstack([Jb[:3] - Ja[:3] + pin.skew(d) @ Ja[3:], Jb[3:] - Ja[3:]])
        w = np.r_[vb.linear - va.linear - np.cross(wa, d), vb.angular - wa]
        ddot = vb.linear - va.linear
        wdot = np.r_[ab.linear - aa.linear - np.cross(aa.angular, d) - np.cross(wa, ddot),
                     ab.angular - aa.angular]
        # d/dt (Raᵀ x) = Raᵀ (ẋ − ωa × x)
        rate = np.r_[Ra.T @ (wdot[:3] - np.cross(wa, w[:3])), Ra.T @ (wdot[3:] - np.cross(wa, w[3:]))]
        rows.append(np.vstack([Ra.T @ J[:3], Ra.T @ J[3:]])[dirs])
        bias.append(rate[dirs])
    return np.vstack(rows), np.concatenate(bias)


def loop_forward_dynamics(model: pin.Model, data: pin.Data,
                          cuts: list[tuple[int, int, list[int]]], q: np.ndarray, v: np.ndarray,
                          tau: np.ndarray, columns: list[int]) -> np.ndarray:
    """q̈ of [H B; Bᵀ 0][q̈; σ] = [τ − nle; −γ] over the constraint rows ``columns`` (those
    of B that are not structurally zero), H = crba, nle = rnea(q, v, 0), Bᵀ and γ of
    :func:`loop_jacobian_and_bias`: robosym's constrained FD at any state."""
    Bt, gamma = loop_jacobian_and_bias(model, data, cuts, q, v)
    H = pin.crba(model, data, q)
    H = np.triu(H) + np.triu(H, 1).T
    nle = pin.rnea(model, data, q, v, np.zeros(model.nv))
    Bt, gamma = Bt[columns], gamma[columns]
    n, m = model.nv, len(columns)
    K = np.block([[H, Bt.T], [Bt, np.zeros((m, m))]])
    x: np.ndarray = np.linalg.solve(K, np.r_[tau - nle, -gamma])[:n]
    return x

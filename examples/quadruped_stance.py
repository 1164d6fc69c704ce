"""The stance of a quadruped (solo12 of example-robot-data): its four feet's contact
Jacobians and the forward dynamics under gravity with the feet free, beside Pinocchio.

    python examples/quadruped_stance.py [model.db]

robosym forms the free-flyer model with the feet's frames (FL_FOOT … are fixed to the lower
legs: the loader merges them into their body and keeps their placement), the forward dynamics
and the centroidal quantities, then evaluates them at a stance: base 0.3 m up, turned 0.2 rad
about z, knees bent.  With Pinocchio installed the same figures are computed by
``getFrameJacobian(LOCAL_WORLD_ALIGNED)``, ``aba`` and ``computeCentroidalMap``.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from robosym import Model

FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]


def solo12() -> Path:
    import pinocchio

    return (Path(pinocchio.__file__).resolve().parents[4] / "share" / "example-robot-data"
            / "robots" / "solo_description" / "robots" / "solo12.urdf")


def stance() -> np.ndarray:
    """q (19): position, quaternion x y z w (a turn of 0.2 rad about z), 12 joints."""
    yaw = 0.2
    quat = [0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]
    legs = [0.0, 0.8, -1.6, 0.0, 0.8, -1.6, 0.0, -0.8, 1.6, 0.0, -0.8, 1.6]
    return np.array([0.0, 0.0, 0.3, *quat, *legs])


def main() -> None:
    path = solo12()
    db = sys.argv[1] if len(sys.argv) > 1 else str(Path(tempfile.mkdtemp()) / "solo.db")
    q, v, tau = stance(), np.zeros(18), np.zeros(18)  # at rest, no torque: the feet are free
    with Model(db) as m:
        m.form(str(path), floating=True, frames=FEET, forward_dynamics=True, centroidal=True,
               replace=True)
        out = m.evaluate(q, qd=v, tau=tau)
    Jc = np.vstack([out[f"J:{f}"][:3] for f in FEET])  # 12 × 18: the feet's linear velocities
    print("feet positions (world):")
    for f in FEET:
        print(f"  {f}: {np.round(out[f'T:{f}'][:, 3], 4)}")
    print(f"contact Jacobian: {Jc.shape}, rank {np.linalg.matrix_rank(Jc)}")
    print(f"centre of mass: {np.round(out['com'], 4)}")
    print(f"FD (feet free, tau = 0): base {np.round(out['FD'][:6], 4)}")
    try:
        import pinocchio as pin
    except ImportError:
        return
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    Jp = np.vstack([pin.getFrameJacobian(model, data, model.getFrameId(f),
                                         pin.LOCAL_WORLD_ALIGNED)[:3] for f in FEET])
    fd = pin.aba(model, data, q, v, tau)
    Ag = pin.computeCentroidalMap(model, model.createData(), q)
    print("beside Pinocchio (max abs difference): "
          f"contact Jacobian {np.abs(Jc - Jp).max():.1e}, FD {np.abs(out['FD'] - fd).max():.1e}, "
          f"Ag {np.abs(out['Ag'] - Ag).max():.1e}")


if __name__ == "__main__":
    main()

# Planar two-link arm in the x-y plane, every parameter symbolic.  Gravity along -y, so the
# gravity terms depend on the configuration.  Links are slender rods: the inertia about the
# centre of mass is I about the y and z axes and zero about the rod's own x axis.
# (The length l2 of the second link does not enter the dynamics, so it is not a parameter.)
name: planar_2r
description: planar 2R arm, all parameters symbolic (textbook example)
source: textbook model (Spong, Hutchinson & Vidyasagar, Robot Modeling and Control, 7.4.1)
geometry: frame
gravity: [0, -9.81, 0]
parameters: {l1: 1.0, m1: 2.0, m2: 1.5, lc1: 0.5, lc2: 0.4, I1: 0.17, I2: 0.08}
links:
  - {name: link1, joint: q1, xyz: [0, 0, 0], axis: [0, 0, 1],
     mass: m1, com: [lc1, 0, 0], inertia: {xx: 0, yy: I1, zz: I1}}
  - {name: link2, joint: q2, xyz: [l1, 0, 0], axis: [0, 0, 1],
     mass: m2, com: [lc2, 0, 0], inertia: {xx: 0, yy: I2, zz: I2}}

# A tree: a torso turning about the vertical axis carries two 3-DOF arms (shoulder pitch,
# shoulder roll, elbow pitch).  General frames as in URDF (origin xyz + rpy, joint axis).
# The right arm's shoulder frame is turned by pi about z, so both arms use the same numbers.
# Dimensions and inertias are plausible values for a small humanoid upper body.
name: torso_two_arms
description: torso yaw joint + two 3-DOF arms (7 joints, a tree)
source: made up for robosym (plausible values)
geometry: frame
links:
  - {name: torso, joint: torso_yaw, parent: base, xyz: [0, 0, 0.3], axis: [0, 0, 1],
     mass: 15.0, com: [0, 0, 0.25], inertia: {xx: 0.40, yy: 0.35, zz: 0.15}}
  - {name: l_shoulder, joint: l_shoulder_pitch, parent: torso, xyz: [0, 0.2, 0.5],
     axis: [0, 1, 0], mass: 2.0, com: [0, 0.05, 0], inertia: {xx: 0.004, yy: 0.003, zz: 0.004}}
  - {name: l_upper_arm, joint: l_shoulder_roll, parent: l_shoulder, xyz: [0, 0.08, 0],
     axis: [1, 0, 0], mass: 2.5, com: [0, 0, -0.15], inertia: {xx: 0.02, yy: 0.02, zz: 0.003}}
  - {name: l_forearm, joint: l_elbow, parent: l_upper_arm, xyz: [0, 0, -0.3],
     axis: [0, 1, 0], mass: 1.5, com: [0, 0, -0.12],
     inertia: [[0.008, 0, 0.0005], [0, 0.008, 0], [0.0005, 0, 0.0015]]}
  - {name: r_shoulder, joint: r_shoulder_pitch, parent: torso, xyz: [0, -0.2, 0.5],
     rpy: [0, 0, 3.141592653589793],
     axis: [0, 1, 0], mass: 2.0, com: [0, 0.05, 0], inertia: {xx: 0.004, yy: 0.003, zz: 0.004}}
  - {name: r_upper_arm, joint: r_shoulder_roll, parent: r_shoulder, xyz: [0, 0.08, 0],
     axis: [1, 0, 0], mass: 2.5, com: [0, 0, -0.15], inertia: {xx: 0.02, yy: 0.02, zz: 0.003}}
  - {name: r_forearm, joint: r_elbow, parent: r_upper_arm, xyz: [0, 0, -0.3],
     axis: [0, 1, 0], mass: 1.5, com: [0, 0, -0.12],
     inertia: [[0.008, 0, 0.0005], [0, 0.008, 0], [0.0005, 0, 0.0015]]}

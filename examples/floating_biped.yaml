# A floating-base biped: a torso moved by Pinocchio's free-flyer joint (base: floating: true)
# and two legs of a hip (about x, then y) and a knee (about y).  q = base position (3), base
# quaternion x y z w (4), the six joints; v = the base twist in the base frame (linear, then
# angular), the six joint rates; H is 12 x 12.  Gravity is in the world frame.
name: floating_biped
description: free-flying torso with two 3-joint legs (floating-base example)
source: illustrative numbers
geometry: frame
parameters: {m_torso: 8.0, l_thigh: 0.3}
base:
  floating: true
  mass: m_torso
  com: [0, 0, 0.1]
  inertia: {xx: 0.12, yy: 0.10, zz: 0.05, xy: 0.002}
links:
  - {name: l_hip, joint: l_hip_x, parent: base, xyz: [0, 0.1, -0.05], axis: [1, 0, 0],
     mass: 0.8, com: [0, 0, -0.02], inertia: {xx: 0.002, yy: 0.002, zz: 0.001}}
  - {name: l_thigh, joint: l_hip_y, xyz: [0, 0, -0.04], axis: [0, 1, 0],
     mass: 1.5, com: [0.01, 0, -0.15], inertia: {xx: 0.012, yy: 0.012, zz: 0.002, xz: 0.0005}}
  - {name: l_shank, joint: l_knee, xyz: [0, 0, -l_thigh], axis: [0, 1, 0],
     mass: 1.0, com: [0, 0, -0.14], inertia: {xx: 0.008, yy: 0.008, zz: 0.001}}
  - {name: r_hip, joint: r_hip_x, parent: base, xyz: [0, -0.1, -0.05], axis: [1, 0, 0],
     mass: 0.8, com: [0, 0, -0.02], inertia: {xx: 0.002, yy: 0.002, zz: 0.001}}
  - {name: r_thigh, joint: r_hip_y, xyz: [0, 0, -0.04], axis: [0, 1, 0],
     mass: 1.5, com: [0.01, 0, -0.15], inertia: {xx: 0.012, yy: 0.012, zz: 0.002, xz: 0.0005}}
  - {name: r_shank, joint: r_knee, xyz: [0, 0, -l_thigh], axis: [0, 1, 0],
     mass: 1.0, com: [0, 0, -0.14], inertia: {xx: 0.008, yy: 0.008, zz: 0.001}}

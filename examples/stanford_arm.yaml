# Stanford arm (Scheinman), standard DH, RRPRRR: joint 3 is prismatic.
# Kinematics as in roboticstoolbox-python models/DH/Stanford.py (after Paul 1981);
# the inertial data are plausible values of the right size (not published data).
name: stanford_arm
description: Stanford arm, 5R + 1P (joint 3 prismatic), standard DH
source: kinematics from roboticstoolbox-python Stanford.py; inertias plausible, not measured
geometry: dh
links:
  - {name: link1, joint: q1, d: 0.412, a: 0, alpha: -1.5707963267948966,
     mass: 9.29, com: [0, 0.0175, -0.1105], inertia: {xx: 0.276, yy: 0.255, zz: 0.071}}
  - {name: link2, joint: q2, d: 0.154, a: 0, alpha: 1.5707963267948966,
     mass: 5.01, com: [0, -0.1054, 0], inertia: {xx: 0.108, yy: 0.018, zz: 0.100}}
  - {name: link3, joint: q3, type: prismatic, theta: -1.5707963267948966, d: 0, a: 0.0203,
     alpha: 0, mass: 4.25, com: [0, 0, -0.6447], inertia: {xx: 0.251, yy: 0.251, zz: 0.006}}
  - {name: link4, joint: q4, d: 0, a: 0, alpha: -1.5707963267948966,
     mass: 1.08, com: [0, 0.092, -0.054], inertia: {xx: 0.002, yy: 0.001, zz: 0.001}}
  - {name: link5, joint: q5, d: 0, a: 0, alpha: 1.5707963267948966,
     mass: 0.63, com: [0, 0.0566, 0.003], inertia: {xx: 0.003, yy: 0.0016, zz: 0.0015}}
  - {name: link6, joint: q6, d: 0.263, a: 0, alpha: 0,
     mass: 0.51, com: [0, 0, 0.1554], inertia: {xx: 0.013, yy: 0.013, zz: 0.0003}}

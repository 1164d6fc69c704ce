# SCARA arm, standard DH, RRPR: two horizontal revolute links, a vertical prismatic quill
# (alpha = pi on link 2 turns z downwards) and a tool roll.  Dimensions and inertias are
# typical of a 0.65 m reach SCARA (plausible values, not a specific product's data).
name: scara
description: SCARA, RRPR, standard DH
source: textbook SCARA DH table (Spong, Hutchinson & Vidyasagar, Robot Modeling and Control, 3.3); numbers plausible
geometry: dh
links:
  - {name: link1, joint: q1, d: 0.4, a: 0.35, alpha: 0,
     mass: 8.0, com: [-0.175, 0, 0], inertia: {xx: 0.02, yy: 0.09, zz: 0.09}}
  - {name: link2, joint: q2, d: 0, a: 0.3, alpha: 3.141592653589793,
     mass: 5.0, com: [-0.15, 0, 0], inertia: {xx: 0.01, yy: 0.04, zz: 0.04}}
  - {name: quill, joint: d3, type: prismatic, d: 0, a: 0, alpha: 0,
     mass: 1.5, com: [0, 0, -0.1], inertia: {xx: 0.006, yy: 0.006, zz: 0.0005}}
  - {name: tool, joint: q4, d: 0.05, a: 0, alpha: 0,
     mass: 0.5, com: [0, 0, 0.02], inertia: {xx: 0.0004, yy: 0.0004, zz: 0.0002}}

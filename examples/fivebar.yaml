# Planar five-bar parallel robot in the x-y plane (gravity along -y), modified DH (frame i
# at joint i, x along the link).  Two 2-link chains from the base pivots (0, 0) and (0.2, 0);
# the loop is cut at the end effector: a revolute cut joint between the tips of the two
# distal links.  Proximal links 0.25 m, distal links 0.3 m, uniform rods.
name: fivebar
description: planar five-bar parallel robot (2 actuated + 2 passive joints, 1 revolute cut)
source: made up for robosym (typical of a planar five-bar pick-and-place robot)
geometry: mdh
gravity: [0, -9.81, 0]
links:
  - {name: left_proximal, joint: q1, parent: base, a: 0, alpha: 0, mass: 0.6,
     com: [0.125, 0, 0], inertia: {xx: 1.0e-5, yy: 0.003125, zz: 0.003125}}
  - {name: left_distal, joint: q2, parent: left_proximal, a: 0.25, alpha: 0, mass: 0.4,
     com: [0.15, 0, 0], inertia: {xx: 1.0e-5, yy: 0.003, zz: 0.003}}
  - {name: right_proximal, joint: q3, parent: base, a: 0.2, alpha: 0, mass: 0.6,
     com: [0.125, 0, 0], inertia: {xx: 1.0e-5, yy: 0.003125, zz: 0.003125}}
  - {name: right_distal, joint: q4, parent: right_proximal, a: 0.25, alpha: 0, mass: 0.4,
     com: [0.15, 0, 0], inertia: {xx: 1.0e-5, yy: 0.003, zz: 0.003}}
closures:
  - name: end_effector
    type: revolute
    a: {body: left_distal, xyz: [0.3, 0, 0]}
    b: {body: right_distal, xyz: [0.3, 0, 0]}

# Planar four-bar linkage in the x-y plane (gravity along -y), standard DH.  The loop
# base -> crank -> coupler -> rocker -> base is cut at the rocker's ground pivot: a revolute
# cut joint between the rocker's tip (origin of DH frame 3) and the base point (0.4, 0, 0).
# Lengths: ground 0.4, crank 0.1, coupler 0.35, rocker 0.3.  Grashof: s + l = 0.1 + 0.4 = 0.5
# <= p + q = 0.35 + 0.3 = 0.65 with the shortest link as the crank: a crank-rocker.
# Links are uniform rods: COM at the middle (DH frame i sits at the distal end),
# I = m l^2 / 12 about the axes across the rod.
name: fourbar
description: planar four-bar crank-rocker, 3 joints + 1 revolute cut joint
source: made up for robosym (Grashof crank-rocker)
geometry: dh
gravity: [0, -9.81, 0]
links:
  - {name: crank, joint: q1, a: 0.1, alpha: 0, mass: 0.5, com: [-0.05, 0, 0],
     inertia: {xx: 1.0e-5, yy: 4.1666666666666669e-4, zz: 4.1666666666666669e-4}}
  - {name: coupler, joint: q2, a: 0.35, alpha: 0, mass: 1.0, com: [-0.175, 0, 0],
     inertia: {xx: 1.0e-5, yy: 0.010208333333333333, zz: 0.010208333333333333}}
  - {name: rocker, joint: q3, a: 0.3, alpha: 0, mass: 0.8, com: [-0.15, 0, 0],
     inertia: {xx: 1.0e-5, yy: 0.006, zz: 0.006}}
closures:
  - name: ground_pivot
    type: revolute
    a: {body: rocker, xyz: [0, 0, 0]}
    b: {body: base, xyz: [0.4, 0, 0]}

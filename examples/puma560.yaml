# PUMA 560, standard Denavit-Hartenberg, roboticstoolbox-python's Puma560 model
# (kinematics and dynamics after Corke & Armstrong-Helouvry 1994), without motor inertia
# and friction.  Inertial data of link i are in DH frame i.  All numeric.
# Loading it warns that links 1 and 3 violate the triangle inequality: expected, these are
# the published values (examples/README.md, "Why puma560.yaml warns").
name: puma560
description: Unimation PUMA 560, 6R, standard DH
source: roboticstoolbox-python models/DH/Puma560.py (Corke & Armstrong-Helouvry 1994)
geometry: dh
gravity: [0, 0, -9.81]
links:
  - name: link1
    joint: q1
    d: 0
    a: 0
    alpha: 1.5707963267948966
    mass: 0
    com: [0, 0, 0]
    inertia: {xx: 0, yy: 0.35, zz: 0}
  - name: link2
    joint: q2
    d: 0
    a: 0.4318
    alpha: 0
    mass: 17.4
    com: [-0.3638, 0.006, 0.2275]
    inertia: {xx: 0.13, yy: 0.524, zz: 0.539}
  - name: link3
    joint: q3
    d: 0.15005
    a: 0.0203
    alpha: -1.5707963267948966
    mass: 4.8
    com: [-0.0203, -0.0141, 0.070]
    inertia: {xx: 0.066, yy: 0.086, zz: 0.0125}
  - name: link4
    joint: q4
    d: 0.4318
    a: 0
    alpha: 1.5707963267948966
    mass: 0.82
    com: [0, 0.019, 0]
    inertia: {xx: 1.8e-3, yy: 1.3e-3, zz: 1.8e-3}
  - name: link5
    joint: q5
    d: 0
    a: 0
    alpha: -1.5707963267948966
    mass: 0.34
    com: [0, 0, 0]
    inertia: {xx: 0.3e-3, yy: 0.4e-3, zz: 0.3e-3}
  - name: link6
    joint: q6
    d: 0
    a: 0
    alpha: 0
    mass: 0.09
    com: [0, 0, 0.032]
    inertia: {xx: 0.15e-3, yy: 0.15e-3, zz: 0.04e-3}

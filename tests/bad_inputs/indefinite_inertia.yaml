name: bad
geometry: dh
links:
  - {name: a, mass: 1, inertia: {xx: 1, yy: 1, zz: -0.5}}

name: bad
geometry: dh
links:
  - {name: l1, mass: 1, a: 0.3, com: [0, 0, 0], inertia: {xx: 0.1, yy: 0.1, zz: 0.1}}
  - {name: l2, mass: 2}
  - {name: l3, mass: -1}

name: bad
geometry: dh
links:
  - {name: a, mass: 1, inertia: [[1, 0.2, 0], [0, 1, 0], [0, 0, 1]]}

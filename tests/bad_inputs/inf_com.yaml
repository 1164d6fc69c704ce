name: bad
geometry: dh
links:
  - {name: a, mass: 1, com: [0, -.inf, 0]}

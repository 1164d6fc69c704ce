name: bad
geometry: dh
parameters: {1: 2.0}
links:
  - {name: a, mass: 1}

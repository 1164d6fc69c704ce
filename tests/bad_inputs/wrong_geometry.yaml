name: bad
geometry: screw
links:
  - {name: a, mass: 1}

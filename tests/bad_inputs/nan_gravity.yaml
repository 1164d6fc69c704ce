name: bad
geometry: dh
gravity: [0, 0, .NaN]
links:
  - {name: a, mass: 1}

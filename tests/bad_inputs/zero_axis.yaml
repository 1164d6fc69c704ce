name: bad
geometry: frame
links:
  - {name: a, mass: 1, axis: [0, 0, 0]}

name: bad
geometry: frame
links:
  - {name: a, mass: 1}

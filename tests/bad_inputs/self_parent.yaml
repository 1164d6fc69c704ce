name: bad
geometry: mdh
links:
  - {name: a, mass: 1, parent: a}

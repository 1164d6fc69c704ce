name: bad
geometry: mdh
links:
  - {name: a, mass: 1, parent: b}
  - {name: b, mass: 1, parent: base}

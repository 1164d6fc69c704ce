name: bad
geometry: mdh
links:
  - {name: a, mass: 1, parent: base}
  - {name: b, mass: 1, parent: c}
  - {name: c, mass: 1, parent: b}

name: bad
geometry: dh
links:
  - {name: a, mass: 1

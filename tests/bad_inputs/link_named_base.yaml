name: bad
geometry: dh
links:
  - {name: base, mass: 1}

name: bad
geometry: dh
parameters: {m: -2.0}
links:
  - {name: l1, mass: m}

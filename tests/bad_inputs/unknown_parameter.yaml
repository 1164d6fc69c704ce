name: bad
geometry: dh
parameters: {l1: 0.3}
links:
  - {name: a, mass: 1, a: l2}

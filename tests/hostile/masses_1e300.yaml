name: heavy
geometry: dh
links:
  - {name: l1, type: revolute, a: 0.5, alpha: 0, d: 0, mass: 1e300, com: [1e300, 0, 0]}

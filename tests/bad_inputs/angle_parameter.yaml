name: bad
geometry: dh
parameters: {al: 1.57}
links:
  - {name: a, mass: 1, alpha: al}

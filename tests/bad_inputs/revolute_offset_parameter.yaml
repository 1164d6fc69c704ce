name: bad
geometry: frame
parameters: {t0: 0.1}
links:
  - {name: a, mass: 1, axis: [0, 0, 1], offset: t0}

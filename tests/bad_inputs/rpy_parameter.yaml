name: bad
geometry: frame
parameters: {r: 0.1}
links:
  - {name: a, mass: 1, axis: [0, 0, 1], rpy: [r, 0, 0]}

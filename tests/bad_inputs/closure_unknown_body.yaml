name: bad
geometry: dh
links:
  - {name: a, mass: 1}
closures:
  - {type: revolute, a: {body: a}, b: {body: ghost}}

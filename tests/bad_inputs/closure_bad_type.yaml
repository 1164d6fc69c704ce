name: bad
geometry: dh
links:
  - {name: a, mass: 1}
closures:
  - {type: universal, a: {body: a}, b: {body: base}}

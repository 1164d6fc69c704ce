name: bad
geometry: dh
links:
  - {name: a, joint: j, mass: 1}
  - {name: b, joint: j, mass: 1}

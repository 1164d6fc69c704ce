name: !!binary aGVsbG8=
geometry: !!set {dh: null}
links:
  - {name: !!timestamp 2001-12-14, type: revolute, a: 0.5, alpha: 0, d: 0, mass: 1}

# Names that are SQL: they reach the database only as bound parameters.
name: "x'); DROP TABLE graph_variable; --"
description: "'; DELETE FROM mechanism; --"
geometry: dh
links:
  - {name: "';DROP/**/TABLE/**/graph_variable;--", joint: "j'--", type: revolute,
     a: 0.4, alpha: 1.5707963267948966, d: 0.1, mass: 2.0, com: [-0.2, 0, 0],
     inertia: {xx: 0.01, yy: 0.02, zz: 0.02}}
  - {name: 'l2";DELETE/**/FROM/**/graph_addend;--', joint: "j2);DROP/**/TABLE/**/mechanism;--",
     type: revolute, a: 0.3, alpha: 0, d: 0, mass: 1.0, com: [-0.15, 0, 0],
     inertia: {xx: 0.005, yy: 0.01, zz: 0.01}}

name: merge
geometry: dh
k0: &k0 {a0: 1, a1: 1, a2: 1, a3: 1, a4: 1, a5: 1, a6: 1, a7: 1}
k1: &k1 {<<: *k0, b: *k0, c: *k0, d: *k0, e: *k0, f: *k0, g: *k0, h: *k0}
k2: &k2 {<<: *k1, b: *k1, c: *k1, d: *k1, e: *k1, f: *k1, g: *k1, h: *k1}
k3: &k3 {<<: *k2, b: *k2, c: *k2, d: *k2, e: *k2, f: *k2, g: *k2, h: *k2}
k4: &k4 {<<: *k3, b: *k3, c: *k3, d: *k3, e: *k3, f: *k3, g: *k3, h: *k3}
k5: &k5 {<<: *k4, b: *k4, c: *k4, d: *k4, e: *k4, f: *k4, g: *k4, h: *k4}
k6: &k6 {<<: *k5, b: *k5, c: *k5, d: *k5, e: *k5, f: *k5, g: *k5, h: *k5}
k7: &k7 {<<: *k6, b: *k6, c: *k6, d: *k6, e: *k6, f: *k6, g: *k6, h: *k6}
links:
  - {<<: *k7, name: l1, type: revolute, a: 0.5, alpha: 0, d: 0, mass: 1}

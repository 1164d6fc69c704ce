name: !!python/object/new:subprocess.check_output [["touch", "robosym_pwned_marker"]]
geometry: dh
links:
  - {name: l1, type: revolute, a: 0.5, alpha: 0, d: 0, mass: 1}

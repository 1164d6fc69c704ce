name: rec
geometry: dh
links: &l [*l]

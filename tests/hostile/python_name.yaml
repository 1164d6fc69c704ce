name: pwn
geometry: dh
links: !!python/name:os.system

# several errors of different kinds, all reported together
sample:
  shape: sphere
  size: [4 um, 4 um]
  spacing: 1 parsec
material:
  density: 2200 Pa
beam:
  young_modulus: -5 GPa
failure:
  criterion: rankine
stop:
  max_step: 10

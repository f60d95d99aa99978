# a unit of the wrong dimension for the key, and a unit on a dimensionless key
sample:
  size: [4 um, 4 um, 4 um]
  spacing: 10 GPa
beam:
  young_modulus: 100 um
  radius_ratio: 0.5 m

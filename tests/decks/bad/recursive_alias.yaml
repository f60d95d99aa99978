sample:
  size: &box [4 um, 4 um, *box]
  spacing: 1 um
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5

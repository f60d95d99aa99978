sample:
  size: [4 um, 4 um, 4 um]
  spacing: 3 furlong
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5

sample:
  source: list
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5

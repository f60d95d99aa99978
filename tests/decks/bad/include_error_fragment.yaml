beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
  radius_ration: 0.5

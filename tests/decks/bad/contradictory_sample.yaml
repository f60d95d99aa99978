# lattice without spacing, box without size
sample:
  source: lattice
  shape: box
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5

# torsion grips of 25 um at each end of a 40 um cylinder: they overlap, no sample between
sample:
  source: random
  shape: cylinder
  radius: 10 um
  length: 40 um
  elements: 2000
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
test:
  type: torsion
  grip_thickness: 25 um
  strain_rate: 1e4
  max_strain: 0.001

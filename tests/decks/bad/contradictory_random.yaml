# random without elements or mean_radius, cylinder without radius/length
sample:
  source: random
  shape: cylinder
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5

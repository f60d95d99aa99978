sample:
  size: [4 um, -4 um, 4 um]
  spacing: 1 um
  volume_fraction: 0.9
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
  poisson_ratio: 0.7
integrator:
  safety: 0
  damping: local
  alpha: 1
output:
  curve_every: 0

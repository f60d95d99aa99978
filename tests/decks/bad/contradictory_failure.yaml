# hydrostatic without threshold, local damping with alpha 0, random with both counts
sample:
  source: random
  size: [4 um, 4 um, 4 um]
  elements: 100
  mean_radius: 0.2 um
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
failure:
  criterion: hydrostatic
integrator:
  damping: local

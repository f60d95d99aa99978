sample:
  source: file
  file: no_such_sample.h5
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5

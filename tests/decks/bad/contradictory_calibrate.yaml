# calibrate: an empty threshold range and an empty radius-ratio bracket
sample:
  size: [4 um, 4 um, 4 um]
  spacing: 1 um
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
calibrate:
  failure: true
  threshold_min: 50 MPa
  threshold_max: 50 MPa
  radius_ratio_min: 0.4
  radius_ratio_max: 0.4

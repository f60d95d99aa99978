sample:
  size: [4 um, 4 um, 4 um]
  spacing: 1 um
beam:
  poisson_ratio: 0.3
boundary:
  - region: all

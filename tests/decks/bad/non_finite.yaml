sample:
  size: [4 um, 4 um, 4 um]
  spacing: 1 um
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
boundary:
  - name: push
    region: all
    velocity: [.inf, 0, .nan]

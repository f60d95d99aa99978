sample:
  size: [4 um, 4 um, 4 um]
  spacing: 1 um
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
---
beam:
  young_modulus: 1 GPa

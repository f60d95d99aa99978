# unknown keys, with and without a close known key
sample:
  size: [4 um, 4 um, 4 um]
  spacng: 1 um
beam:
  young_modulos: 100 GPa
  young_modulus: 100 GPa
  radius_ratio: 0.5
colour: blue

# A random packing the builder refuses: found when the deck is read (granosim check), at the
# key's place, not after the run has started building.
sample:
  source: random
  shape: box
  size: [10 um, 10 um, 10 um]
  elements: 3
  volume_fraction: 0.63
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5

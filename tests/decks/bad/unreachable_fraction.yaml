# A volume fraction inside the deck's range but beyond what a random packing reaches: found
# when the deck is read, at the key's place.
sample:
  source: random
  shape: cylinder
  radius: 5 um
  length: 20 um
  elements: 2000
  volume_fraction: 0.7
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5

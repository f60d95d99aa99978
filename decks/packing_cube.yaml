# A random close packed cube for `granosim sample` (DESIGN.md 3.1): 10 um, 1 000 elements by
# default, Delaunay bonds. With scripts/packing_profile it shows how the flat faces' looser
# first layer limits small samples:
#   granosim sample decks/packing_cube.yaml --out out/packing_cube
#   scripts/packing_profile out/packing_cube/sample.h5
# (--set sample.elements=10000 for the larger cube). A run of it is a single step of the
# free, stress-free sample.
include: [materials/silica.yaml]   # calibrated beam.* (granosim calibrate, DESIGN.md 4)
title: random close packed cube
sample:
  source: random
  shape: box
  size: ["10 um", "10 um", "10 um"]
  elements: 1000
  radius_dispersion: 0.25
  volume_fraction: 0.63
  bonding: delaunay
  seed: 5
material:
  density: "2200 kg/m^3"
  young_modulus: "72.5 GPa"
  poisson_ratio: 0.17
stop:
  max_steps: 1

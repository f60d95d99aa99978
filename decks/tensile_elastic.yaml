# CI-sized elastic tensile test (DESIGN.md 3.6, paper sections 2.2-3): one strain increment
# of 1e-4 relaxed to equilibrium on a random close packed cylinder of about 5 000 elements
# with Delaunay bonds, measuring E_M and nu_M with the calibrated beam parameters. The
# cylinder is the calibration's (decks/calibrate_silica.yaml, radius 10 um, length 40 um)
# with fewer elements; the seed (11) differs from the calibration's seeds 1-4.
#   granosim run decks/tensile_elastic.yaml --out out/tensile_elastic
# scripts/convergence_elastic runs this deck with --set sample.elements, sample.seed,
# sample.bonding and beam.* (contact bonds get their own calibrated values).
# Targets (reference/andre2013.yaml): E_M = 72.5 GPa, nu_M = 0.17.
include: [materials/silica.yaml]   # calibrated beam.* (granosim calibrate, DESIGN.md 4)
title: tensile elastic measurement
sample:
  source: random
  shape: cylinder
  radius: "10 um"
  length: "40 um"
  elements: 5000
  radius_dispersion: 0.25
  volume_fraction: 0.63
  bonding: delaunay
  seed: 11
material:
  density: "2200 kg/m^3"
  young_modulus: "72.5 GPa"
  poisson_ratio: 0.17
integrator:
  time_step: auto
  damping: local             # dynamic relaxation of the increment to equilibrium
  alpha: 0.7
test:
  type: tensile
  grip_thickness: "2 um"
  method: relaxation
  increment: 1e-4
  increments: 1
  tolerance: 1e-4            # tightened to 1e-6, E_M moves by 8e-5 and nu_M by < 0.2 % (relative)
  max_strain: 0.001
stop:
  max_steps: 1000000
output:
  fields: false
  curve_every: 1000
  curves: [step, time, kinetic_energy]

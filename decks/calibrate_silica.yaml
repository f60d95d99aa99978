# Elastic (and failure) calibration of the beam parameters against silica glass
# (DESIGN.md 4, paper sections 2.2 and 5): E_M = 72.5 GPa, nu_M = 0.17, tensile strength
# 50 MPa, on four random close packed cylinders of about 10 000 elements with Delaunay bonds.
#   granosim calibrate decks/calibrate_silica.yaml --out out/calibrate_silica \
#       --set calibrate.output=decks/materials/silica.yaml
title: silica calibration
sample:
  source: random
  shape: cylinder
  radius: "10 um"
  length: "40 um"
  elements: 10000
  radius_dispersion: 0.25
  volume_fraction: 0.63
  bonding: delaunay
  seed: 1
material:
  density: "2200 kg/m^3"
  young_modulus: "72.5 GPa"
  poisson_ratio: 0.17
beam:
  young_modulus: "100 GPa"   # starting value: rescaled exactly by step 2
  poisson_ratio: 0.3
  radius_ratio: 0.7          # starting value: searched by step 1
integrator:
  time_step: auto
  damping: local             # relaxation to equilibrium (quasi-static increments)
  alpha: 0.7
test:
  type: tensile
  grip_thickness: "2 um"
  method: relaxation
  increment: 1e-4
  increments: 1
  tolerance: 1e-4
  strain_rate: 2000          # failure runs (calibrate.failure): continuous loading, 1/s
  max_strain: 0.003
stop:
  max_steps: 1000000
calibrate:
  young_modulus: "72.5 GPa"
  poisson_ratio: 0.17
  strength: "50 MPa"
  seeds: 4
  radius_ratio_min: 0.4
  radius_ratio_max: 1.0
  poisson_tolerance: 0.001
  failure: false
output:
  fields: false

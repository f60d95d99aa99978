# Torsion test to failure (DESIGN.md 3.6, paper section 5.2, Table 1 and Fig. 10): the
# cylinder of decks/tensile.yaml (about 10 000 elements, radius 10 um, length 40 um, Delaunay
# bonds, calibrated silica parameters, hydrostatic criterion). The clamped grips (2 um slabs)
# turn in opposite senses about the axis at a surface shear strain rate phi' R / L = 1e4 /s;
# their axial position is free. Failure stress = 2 T_max / (pi R^3). The crack should follow
# a helix at 45 degrees to the axis (scripts/validate_table1 fits it to critical_elements.csv).
#   granosim run decks/torsion.yaml --out out/torsion
# scripts/validate_table1 runs it with sample.seed = 21..24. Paper Table 1: 49.4 +- 1.8 MPa.
title: torsion failure test
include: [materials/silica.yaml]
sample:
  source: random
  shape: cylinder
  radius: "10 um"
  length: "40 um"
  elements: 10000
  radius_dispersion: 0.25
  volume_fraction: 0.63
  bonding: delaunay
  seed: 21
material:
  density: "2200 kg/m^3"
  young_modulus: "72.5 GPa"
  poisson_ratio: 0.17
failure:
  criterion: hydrostatic     # threshold: materials/silica.yaml (failure calibration)
integrator:
  time_step: auto
  safety: 0.25               # 0.25 x sqrt(m/k): within 0.4 % of 0.1 x (near the paper's step) on
                             # seeds 21-24; 0.55 x diverges (scripts/study_failure_stability)
  damping: local
  alpha: 0.7
test:
  type: torsion
  grip_thickness: "2 um"
  method: loading
  strain_rate: 1e4           # 1/s, surface shear strain rate
  max_strain: 0.008
  check_interval: 20
  stop_drop: 0.5
stop:
  max_steps: 2000000
output:
  fields: true
  curve_every: 200
  curves: [step, time, kinetic_energy, elastic_energy, broken_beams, critical_elements]

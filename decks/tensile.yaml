# Tensile test to failure (DESIGN.md 3.6, paper section 5 and Table 1): a random close packed
# cylinder of about 10 000 elements (radius 10 um, length 40 um, Delaunay bonds; the
# calibration's cylinder) with the calibrated silica parameters and the hydrostatic failure
# criterion. The grips (2 um slabs at each end) are pulled apart at a nominal strain rate of
# 1e4 /s: failure after about 70 ns, some ten wave transits along the cylinder (c = 5.7 km/s),
# slow enough not to change the strength (scripts/study_failure_stability). The test stops
# when the stress has fallen below half its peak; the peak is the tensile strength.
#   granosim run decks/tensile.yaml --out out/tensile
# scripts/validate_table1 runs it with sample.seed = 21..24 (the failure calibration uses
# seeds 1..4). Target (reference/andre2013.yaml): 50 MPa; paper Table 1: 49.5 +- 2.2 MPa.
title: tensile failure test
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
  damping: local             # quasi-static loading: damps the elastic waves
  alpha: 0.7
test:
  type: tensile
  grip_thickness: "2 um"
  method: loading
  strain_rate: 1e4           # 1/s
  max_strain: 0.003          # about 4x the failure strain
  check_interval: 20
  stop_drop: 0.5
stop:
  max_steps: 2000000
output:
  fields: true               # first and last state: the crack in ParaView (fields.xmf)
  curve_every: 200
  curves: [step, time, kinetic_energy, elastic_energy, broken_beams, critical_elements]

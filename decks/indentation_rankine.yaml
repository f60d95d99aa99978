# Criterion comparison (paper section 4.1, Figs. 6-7): the quick indentation scene of
# decks/indentation_quick.yaml with the "standard" per-beam Rankine criterion (eq. 1;
# DESIGN.md 3.4) instead of the hydrostatic one. Same sample, indenter and damping; run to
# the travel at which the hydrostatic deck reaches ruin (the ruin stop is off, see stop).
#   granosim run decks/indentation_rankine.yaml --out out/indentation_rankine
#   scripts/plot_indentation out/indentation_rankine --points broken
# Threshold: 150 MPa, for a macroscopic tensile strength of 50 MPa. First estimate: a beam
# along the load of a sample strained by e carries N/A = E_mu e (affine strain), that is
# E_mu / E_M x the macroscopic stress = 80.2 / 72.5 x 50 = 55 MPa at 50 MPa, and oblique
# beams add a bending stress r M / I of the same order, so about 100 MPa. Measured on
# decks/tensile.yaml (10 000 elements, seed 21) with failure.criterion=rankine and
# failure.rankine_threshold set: 150 MPa gives
# a tensile strength of 50.5 MPa and 175 MPa gives 58.1 MPa (strength = 0.33 x threshold):
# the non-affine beam stresses are about 3 times the macroscopic stress, not 2.
include: [materials/silica.yaml]   # calibrated beam.* (granosim calibrate, DESIGN.md 4)
title: spherical indentation (quick), rankine criterion
sample:
  source: random
  shape: box
  size: ["20 um", "14 um", "20 um"]
  elements: 14000
  radius_dispersion: 0.25
  volume_fraction: 0.63
  bonding: delaunay
  seed: 1
material:
  density: "2200 kg/m^3"
  young_modulus: "72.5 GPa"      # the element side of the Hertz contact (eq. 6)
  poisson_ratio: 0.17
failure:
  criterion: rankine
  rankine_threshold: "150 MPa"     # 50 MPa tensile strength, see above
integrator:
  time_step: "3e-11 s"             # 2 x the paper's 1.5e-11 s (6.2): 0.25 x sqrt(m/k) here
  damping: local
  alpha: 0.5
indenter:
  enabled: true
  radius: "10 um"
  young_modulus: "1054 GPa"
  poisson_ratio: 0.1
  velocity: "1 m/s"                # as the quick deck (see its velocity note)
boundary:
  - name: bottom
    region: face
    face: -y
    thickness: "0.5 um"            # the bottom layer of elements (mean radius 0.38 um)
    fix: [y]
stop:
  max_steps: 2000000
  max_travel: "0.7 um"             # about the hydrostatic quick deck's travel at ruin (0.73 um)
  ruin_fraction: 0                 # off: beams under the first contacts break at 0.1 mN and
                                   # the load dips at once, which the ruin rule takes for ruin
output:
  curve_every: 100
  field_every: 15000               # a few snapshots (plus the first and the last)
  curves: [step, time, kinetic_energy, elastic_energy, broken_beams, critical_elements,
           indenter]

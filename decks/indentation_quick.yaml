# Spherical indentation, quick scene (DESIGN.md 3.5, paper section 6): the README's default
# indentation run. A silica block of 20 x 14 x 20 um (x, y, z; the paper's is 40 x 20 x 40)
# with about 14 000 random close packed elements of the paper scene's size (mean radius
# 0.38 um) and Delaunay beams (about 97 000 beams), the calibrated silica beams, and the
# paper's indenter (diamond, R = 10 um, 1054 GPa, nu 0.1) pushed along -y into the top face
# (+y) until ruin. Bottom face held in y (paper 6.1), other faces free. Cracking starts at
# the surface on a ring around the contact and grows down and out as a cone; the block is
# too narrow for the paper's whole cone (its flank reaches the sides), so the paper's
# figures come from decks/indentation_paper.yaml. 14 um rather than 10 um of thickness:
# under a 10 um block the bottom face cracks while the cone is still growing (the support
# layer: see boundary below; the block's lateral expansion grows with the load over H).
#   granosim run decks/indentation_quick.yaml --out out/indentation_quick
#   scripts/plot_indentation out/indentation_quick
# Indenter velocity: 1 m/s, the fastest speed that keeps the answer of the paper's 0.3 m/s:
# scripts/sweep_indentation --velocities 0.3,1,3,10 --alphas 0.3,0.7 --seeds 2,3,4,5,6 --jobs 2
# (this deck on 6 random samples, seeds 1-6, 1 thread per run). Bias against 0.3 m/s on the
# same samples (mean +- standard error): 1 m/s P_f^min +5.0 +- 2.6 %, P_f^max -3.2 +- 3.6 %,
# cone angle +2.9 +- 3.1 deg, 3.4 times faster (kept); 3 m/s +5.3 %, +6.4 %, +3.3 +- 2.6 deg
# (the angle just beyond the 3 deg tolerance); 10 m/s P_f^max +42 %. The angle biases are
# all within about one standard error of zero: the quick block's cone reaches its side
# faces, whose own cracks make one sample's angle move by 5-10 deg between settings (two of
# the six 0.3 m/s runs give 22 and 24 deg, the others 35-38), so compare over samples.
# This sample (seed 1) at 1 m/s: 48 571 steps to ruin, P_f 22.7 / 145.7 mN, cone at P_f^max
# 34.8 deg (median of 8 sectors, spread 14.3), 7.2 um, 11.9 um.
# Damping: local (Cundall) alpha 0.5, the paper's "purely numerical damping factor" (6.2).
# Sweep (at 3 m/s, against the alpha 0.5 run): alpha 0.3 / 0.5 / 0.7 give P_f^max
# 143.2 / 158.4 / 177.9 mN (-9.6 %, +12.3 %), with P_f^min (22.7 mN) unchanged and the cone
# angle 33.5 / 34.1 / 33.5 deg. Element count (3 m/s, seed 1): 10 000 / 14 000 / 20 000
# elements give P_f^max 183 / 158 / 137 mN and 37.3 / 34.1 / 38.7 deg (5 000: no cone).
# Failure: hydrostatic (eq. 2-4) with the calibrated threshold of decks/materials/silica.yaml
# (33.7 MPa for a 50 MPa tensile strength with our Omega_i convention, DESIGN.md 3.4).
include: [materials/silica.yaml]   # calibrated beam.* (granosim calibrate, DESIGN.md 4)
title: spherical indentation (quick)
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
  criterion: hydrostatic           # threshold: the calibrated one of materials/silica.yaml
integrator:
  time_step: "1.5e-11 s"           # the paper's (6.2): 0.134 x sqrt(m/k) here (auto: 0.1 x)
  damping: local
  alpha: 0.5
indenter:
  enabled: true
  radius: "10 um"
  young_modulus: "1054 GPa"
  poisson_ratio: 0.1
  velocity: "1 m/s"
boundary:
  - name: bottom
    region: face
    face: -y
    thickness: "0.5 um"            # the bottom layer of elements (mean radius 0.38 um)
    fix: [y]
    # The support layer may crack (the default, written out). Its elements are held in y;
    # their stress includes the support's reaction (failure.contact_loads). They are still
    # the first critical ones (at 14.6 mN, 11.8 without the reaction; P_f^min counts the
    # cone region, the upper half, only: 22.7 mN). With breakable: false (1 m/s): the same
    # P_f^min, then damage through the whole block from about 150 mN on and ruin at 275 mN
    # after 103 619 steps (338 s), so the cone at P_f^max would be measured in a ruined
    # block.
    breakable: true
stop:
  max_steps: 2000000
  max_travel: "4 um"               # safety net: ruin comes first (about 0.6 um)
  ruin_fraction: 0.6               # into the ruin zone: load below 60 % of its peak after cracking
output:
  curve_every: 100
  field_every: 15000               # a few snapshots (plus the first and the last)
  curves: [step, time, kinetic_energy, elastic_energy, broken_beams, critical_elements,
           indenter]

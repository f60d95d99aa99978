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
# Indenter velocity: 1 m/s, the fastest speed that keeps the answer of the paper's 0.3 m/s
# (its mean bias over samples within 10 % on P_f^min and P_f^max and 3 deg on the cone
# angle, with one standard error to spare):
#   scripts/sweep_indentation --velocities 0.3,1,3,10 --seeds 2,3,4,5,6,7,8,9,10,11,12
# (this deck on 12 random samples, seeds 1-12, 1 thread per run, the time step below). Bias
# against 0.3 m/s on the same samples (mean +- standard error): 1 m/s P_f^min +4.0 +- 2.5 %,
# P_f^max -3.4 +- 3.3 %, cone angle +0.8 +- 1.9 deg, 3.4 times faster (kept); 3 m/s
# +4.1 +- 2.6 %, +9.4 +- 2.7 %, +0.9 +- 1.6 deg (P_f^max at the edge of the tolerance: not
# kept); 10 m/s P_f^max +44.5 +- 3.8 %. One sample's angle moves by 5-10 deg between
# settings (the quick block's cone reaches its side faces, whose own cracks join it; seed 1
# gives 21.5 deg at 0.3 m/s and 35.9 deg at 1 m/s), so the comparison needs many samples:
# with 6 (seeds 1-6) the 1 m/s angle bias read +3.9 +- 3.0 deg.
# Time step: 3e-11 s, twice the paper's 1.5e-11 s: 0.25 x the stability estimate
# sqrt(m/k) = 1.20e-10 s of these samples. At 1 m/s on seeds 1-6, against the paper's
# 1.5e-11 s (scripts/sweep_indentation --velocities 1 --time-steps 0.5,1.5,2,2.5 --seeds
# 2,3,4,5,6): 3e-11 s P_f^min +0.0 %, P_f^max +1.3 +- 1.4 %, angle +0.7 +- 1.1 deg, 2.2 times
# faster; 4.5e-11 s (0.375 x) +0.0 %, +1.7 +- 2.0 %, -1.5 +- 0.4 deg, 3.1 times faster;
# 6e-11 s (0.5 x) goes unstable on one sample of six within 100 steps (and on the paper
# deck's sample within 200), 7.5e-11 s on all six. So 4.5e-11 s also keeps the answer, but
# 3e-11 s keeps a factor 2 below the first unstable time step (the run header prints the
# ratio; the stability guard stops a run that diverges, exit 3).
# The sweeps and studies in these comments ran with the failure threshold of the calibration
# at 0.1 x sqrt(m/k) (33.741 MPa); the recalibration at the mechanical decks' 0.25 x gave
# 33.715 MPa (0.08 % lower). With it, this sample (seed 1): 24 532 steps to ruin, P_f 22.7 /
# 148.1 mN, cone at P_f^max 34.5 deg (median of 8 sectors, spread 4.0), 7.2 um (spread
# 1.5), 11.7 um (spread 0.8)
# (with 33.741 MPa: 24 301 steps, 22.7 / 145.8 mN, 35.9 deg, spread 14.8, 7.0 um, 11.8 um).
# Damping: local (Cundall) alpha 0.5, the paper's "purely numerical damping factor" (6.2).
# Sweep (at 3 m/s and 1.5e-11 s, against the alpha 0.5 run): alpha 0.3 / 0.5 / 0.7 give
# P_f^max 143.2 / 158.4 / 177.9 mN (-9.6 %, +12.3 %), with P_f^min (22.7 mN) unchanged and
# the cone angle 33.5 / 34.1 / 33.5 deg. Element count (3 m/s, 1.5e-11 s, seed 1): 10 000 /
# 14 000 / 20 000 elements give P_f^max 183 / 158 / 137 mN and 37.3 / 34.1 / 38.7 deg
# (5 000: no cone).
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
  time_step: "3e-11 s"             # 2 x the paper's 1.5e-11 s (6.2): 0.25 x sqrt(m/k) here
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
    # cone region, the upper half, only: 22.7 mN). With breakable: false (1 m/s and
    # 1.5e-11 s): the same P_f^min, then damage through the whole block from about 150 mN on
    # and ruin at 275 mN after 103 619 steps (338 s), so the cone at P_f^max would be
    # measured in a ruined block. Held in x, y and z (clamped, not the paper's support;
    # 2026-12-14): no median crack and no ruin up to stop.max_travel (4 um, 2.30 N, 1 450
    # critical elements; cone 32.8 deg, 9.1 um long, 16.1 um across), so no P_f^max either.
    breakable: true
stop:
  max_steps: 2000000
  max_travel: "4 um"               # safety net: ruin comes first (0.74 um)
  ruin_fraction: 0.6               # into the ruin zone: load below 60 % of its peak after cracking
output:
  curve_every: 100
  field_every: 15000               # a few snapshots (plus the first and the last)
  curves: [step, time, kinetic_energy, elastic_energy, broken_beams, critical_elements,
           indenter]

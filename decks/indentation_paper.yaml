# Spherical indentation, the paper's scene (DESIGN.md 3.5, paper sections 6.1-6.2): a silica
# block of 40 x 20 x 40 um (x, y, z; indented face +y) with about 80 000 random close packed
# elements and Delaunay beams (about 563 000 beams, 14 per element counted from both ends),
# the calibrated silica beams, and the paper's indenter (diamond, R = 10 um, 1054 GPa,
# nu 0.1) pushed along -y until ruin (DESIGN.md 3.5: the paper's 80 000 steps at 0.3 m/s are
# only 0.36 um of travel, too short for the reported loads). Bottom face held in y (6.1).
#   scripts/validate_indentation            (runs this deck, prints Table 5 beside ours)
#   granosim run decks/indentation_paper.yaml --threads 2 --out out/indentation_paper
# Indenter velocity: 1 m/s, the fastest speed that keeps the answer of the paper's 0.3 m/s
# in the quick scene's sweep on 12 samples (scripts/sweep_indentation
# --seeds 2,3,4,5,6,7,8,9,10,11,12; see the quick deck): bias P_f^min +4.0 +- 2.5 %, P_f^max -3.4 +- 3.3 %, cone angle
# +0.8 +- 1.9 deg (3 m/s: P_f^max +9.4 +- 2.7 %, at the edge of the 10 % tolerance).
# Damping: local (Cundall) alpha 0.5, the paper's "purely numerical damping factor" (6.2).
# Time step: 3e-11 s, twice the paper's 1.5e-11 s (the same element size as the paper's,
# mean radius 0.38 um), 0.25 x the stability estimate sqrt(m/k) = 1.20e-10 s; in the quick
# scene's sweep on 6 samples it moves P_f^max by +1.3 +- 1.4 % and the cone angle by
# +0.7 +- 1.1 deg against 1.5e-11 s (see the quick deck). This sample diverges at 0.5 x
# (6e-11 s, within 200 steps; the stability guard stops it, exit 3).
# Measured (scripts/validate_indentation --threads 2, seed 1; threshold 33.715 MPa): 29 547
# steps to ruin; P_f^min 19.5 mN, P_f^max 175.2 mN; cone at P_f^max 34.9 deg (median of 8
# sectors; spread 12.7), length 10.2 um, surface diameter 14.8 um; 19.4 ns per bond-step on
# 2 threads, 339 s in all (5.6 min, sample build included). A second sample (--set
# sample.seed=2): 27 896 steps, P_f 14.7 / 158.2 mN, cone 30.6 deg (spread 10.5), 12.4 um,
# 10.5 um, 326 s. With the earlier threshold 33.741 MPa (see the quick deck): 29 457 and
# 27 885 steps, P_f 19.5 / 175.5 and 14.7 / 158.4 mN, 34.8 and 30.1 deg, 10.2 and 12.7 um,
# 14.8 and 10.4 um; with it and the paper's 1.5e-11 s: 58 953 and 55 965 steps, P_f 19.5 /
# 175 and 14.7 / 159 mN, 33.9 and 30.0 deg, 10.1 and 12.7 um, 14.4 and 10.7 um, in 768 and
# 789 s.
# So this scene's P_f^max lies below the experiment's 200-500 mN on both samples. What ends
# the run: a median crack through the axis, rising from the support, splits the block in
# the last few per cent of the load (crack_pattern.png). The same scene 30 um thick
# (decks/indentation_thick.yaml, 120 000 elements) splits later: P_f^max 352 / 342 mN,
# cone 28.2 / 28.3 deg, surface diameter 14.8 / 14.3 um, but 17.5 / 18.3 um long (seeds 1
# and 2).
# Hull edges: with sample.hull_edge_factor 1.5 (DESIGN.md's first value; cardinal 13.02,
# the paper's 13) and its own calibration (E_mu 97.80 GPa, radius ratio 0.6865, threshold
# 29.91 MPa; granosim calibrate decks/calibrate_silica.yaml, then decks/calibrate_failure.yaml,
# both with --set sample.hull_edge_factor=1.5, in a copy of decks/), seeds 1 and 2 gave
# P_f 36.7 / 194.0 and 44.6 / 188.7 mN, cones 30.2 and 30.6 deg, 12.8 and 12.8 um long,
# 12.4 and 12.0 um across: P_f^max 11 and 19 % higher than with 2.5, still below 200 mN,
# and the cones longer and narrower. So the skin's surface edges are not what keeps this
# block below the experiment's range; the default stays 2.5 (core/sample/delaunay.cpp).
# Element stress: failure.contact_loads true (the default) adds the support's reactions
# and the indenter's contact forces to the stress of the elements they act on. With false
# (the beams only, eq. 2 literally) the same seeds gave P_f^max 180 and 164 mN.
# Failure: hydrostatic (eq. 2-4) with the calibrated threshold of decks/materials/silica.yaml
# (33.7 MPa for a 50 MPa tensile strength with our Omega_i convention, DESIGN.md 3.4).
include: [materials/silica.yaml]   # calibrated beam.* (granosim calibrate, DESIGN.md 4)
title: spherical indentation (paper scene)
sample:
  source: random
  shape: box
  size: ["40 um", "20 um", "40 um"]
  elements: 80000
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
    # their stress includes the support's reaction (failure.contact_loads). They still
    # crack (the in-plane hull beams of the face, stretched by the block's lateral
    # expansion): seed 1's first at 27 mN, 50 by 115 mN, 100 by 167 mN (without the
    # reaction: 22, 74 and 97 mN). With breakable: false (measured at 3 m/s, seed 1, before
    # contact_loads): P_f^min unchanged (19 mN, at the top), no ruin up to 564 mN (47 700
    # steps, 18 300 critical elements, mostly diffuse damage), so the cone at P_f^max would
    # be measured in a ruined block.
    breakable: true
stop:
  max_steps: 2000000
  max_travel: "4 um"               # safety net: ruin comes first (0.89 um)
  ruin_fraction: 0.6               # into the ruin zone: load below 60 % of its peak after cracking
output:
  curve_every: 100
  field_every: 40000               # a few snapshots (plus the first and the last)
  curves: [step, time, kinetic_energy, elastic_energy, broken_beams, critical_elements,
           indenter]

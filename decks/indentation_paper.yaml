# Spherical indentation, the paper's scene (DESIGN.md 3.5, paper sections 6.1-6.2): a silica
# block of 40 x 20 x 40 um (x, y, z; indented face +y) with about 80 000 random close packed
# elements and Delaunay beams (about 563 000 beams, 14 per element counted from both ends),
# the calibrated silica beams, and the paper's indenter (diamond, R = 10 um, 1054 GPa,
# nu 0.1) pushed along -y until ruin (DESIGN.md 3.5: the paper's 80 000 steps at 0.3 m/s are
# only 0.36 um of travel, too short for the reported loads). Bottom face held in y (6.1).
#   scripts/validate_indentation            (runs this deck, prints Table 5 beside ours)
#   granosim run decks/indentation_paper.yaml --threads 2 --out out/indentation_paper
# Indenter velocity: 1 m/s, the fastest speed that keeps the answer of the paper's 0.3 m/s
# in the quick scene's sweep on 4 samples (scripts/sweep_indentation --seeds 2,3,4; see the
# quick deck: 3 m/s flattens the cone by 5.5 +- 0.9 deg).
# Damping: local (Cundall) alpha 0.5, the paper's "purely numerical damping factor" (6.2).
# Time step: the paper's 1.5e-11 s (the same element size as the paper's, mean radius
# 0.38 um). Measured (scripts/validate_indentation --threads 2, seed 1): 59 296 steps to
# ruin; P_f^min 19.5 mN, P_f^max 180 mN; cone at P_f^max 30 +- 17 deg (sector mean),
# length 16.0 um, surface diameter 17.7 um; 20.3 ns per bond-step on 2 threads, 688 s in
# all (11.5 min, sample build included). At 3 m/s (before the sweep on several samples
# moved the decks to 1 m/s): 25 774 steps, P_f 19.4 / 202 mN, cone 27 +- 13 deg, 17.5 um,
# 15.0 um, 332 s. A second sample at 1 m/s (--set sample.seed=2): 56 493 steps, P_f 14.7 /
# 164 mN, cone 28 +- 10 deg, 14.6 um, 11.6 um, 770 s in a slow period of the machine. So
# this scene's P_f^max lies below the experiment's 200-500 mN (180 and 164 mN on two
# samples); the 3 m/s run's 202 mN was within the sample scatter of that (quick scene at
# 1 m/s: 125-156 mN on 4 samples, about 9 %).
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
    # The support layer may crack (the default, written out). Its elements carry long
    # in-plane hull beams that the block's lateral (Poisson) expansion stretches, and from
    # about 25 mN on they go critical over the whole face; their cracking is what ends this
    # run (at 202 mN at 3 m/s, 180 mN at 1 m/s). With breakable: false (measured at 3 m/s,
    # seed 1): P_f^min unchanged (19 mN, at the top), no ruin up to 564 mN (47 700 steps,
    # 18 300 critical elements, mostly diffuse damage), so the cone at P_f^max would be
    # measured in a ruined block.
    breakable: true
stop:
  max_steps: 2000000
  max_travel: "4 um"               # safety net: ruin comes first (about 1 um)
  ruin_fraction: 0.6               # into the ruin zone: load below 60 % of its peak after cracking
output:
  curve_every: 100
  field_every: 40000               # a few snapshots (plus the first and the last)
  curves: [step, time, kinetic_energy, elastic_energy, broken_beams, critical_elements,
           indenter]

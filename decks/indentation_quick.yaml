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
# Indenter velocity: 3 m/s, ten times the paper's 0.3 m/s: 17 576 steps to ruin, 34 s on
# 2 threads. scripts/sweep_indentation --velocities 1,3,10 --alphas 0.3,0.7 --jobs 2 on this
# deck (1 thread per run): P_f^min does not depend on the speed (22.7, 22.7, 22.2 mN at 1, 3
# and 10 m/s), P_f^max grows with it (135.4, 144.9 (+7 %), 190.8 mN (+41 %)) and the cone
# angle falls (38.4, 33.2, 30.5 deg). 3 m/s keeps P_f within 10 % of the 1 m/s run, 2.4 times
# faster, but moves the angle by 5 deg, more than the sweep's 3 deg tolerance; the angle of
# one run also moves by about 2 deg with round-off-level changes (36.6 deg at 1 m/s with the
# binary before the orientation renormalisation by a Newton step).
# Damping: local (Cundall) alpha 0.5, the paper's "purely numerical damping factor" (6.2).
# Sweep: alpha 0.3 / 0.5 / 0.7 give P_f^max 139.2 / 144.9 / 158.2 mN, with P_f^min
# (22.7 mN) unchanged and the cone angle within 3 deg (31.1-33.2 deg).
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
  velocity: "3 m/s"
boundary:
  - name: bottom
    region: face
    face: -y
    thickness: "0.5 um"            # the bottom layer of elements (mean radius 0.38 um)
    fix: [y]
    # The support layer may crack (the default, written out). Here its elements are the
    # first critical ones (at 11.7 mN; P_f^min counts the cone region, the upper half, only:
    # 22.7 mN), and its cracking ends the run at 145 mN. With breakable: false (measured):
    # the same P_f^min, ruin at 512 mN after 50 167 steps (157 s), the block split by a
    # median crack and diffuse damage (cone at P_f^max 36.0 deg, 9.2 um, 12.4 um).
    breakable: true
stop:
  max_steps: 2000000
  max_travel: "4 um"               # safety net: ruin comes first (about 0.6 um)
  ruin_fraction: 0.6               # into the ruin zone: load below 60 % of its peak after cracking
output:
  curve_every: 100
  field_every: 5000                # a few snapshots (plus the first and the last)
  curves: [step, time, kinetic_energy, elastic_energy, broken_beams, critical_elements,
           indenter]

# The paper's scene (decks/indentation_paper.yaml: same element size, beams, indenter,
# velocity, damping, time step, support and stop) with a 30 um thick block instead of 20 um:
# 40 x 30 x 40 um, 120 000 elements. A probe of what limits P_f^max in the paper scene.
#   granosim run decks/indentation_thick.yaml --threads 2 --out out/indentation_thick
#   scripts/plot_indentation out/indentation_thick
#   scripts/validate_indentation --deck decks/indentation_thick.yaml   (beside Table 5)
# In the 20 um block the run ends with a median crack through the axis that rises from the
# frictionless support and splits the block (crack_pattern.png of the paper deck), at
# P_f^max = 175 mN on seed 1, while the cone is still growing. The stresses the load sets
# up at the support fall with the block's thickness H (as P / H^2 far below the contact),
# so a thicker block should split later, and it does. Measured here (seed 1, threshold
# 33.715 MPa, 1 thread): 43 468 steps to ruin in 2 028 s, in one of the machine's slow
# periods (the paper deck took 636 s on 2 threads in the same hour, against 339 s in a fast
# one). P_f^min 18.8 mN (paper deck
# 19.5), P_f^max 351.8 mN (paper deck 175.2; the experiment's range is 200-500 mN, the
# paper's simulation 320 mN). Cone at P_f^max: angle 28.2 deg (sector spread 2.1; paper
# 27-28), surface diameter 14.8 um (paper 13.5, experiment 15.0), length 17.5 um (paper
# 7.8-8.3): our cone keeps growing with the load, and by 300 mN its surface ring reaches the
# block's side faces. The same fits as the load grows (the fit of scripts/
# validate_indentation's growth rows, on the critical elements up to each load; seed 1):
#   load (mN)        150    175    200    250    300    350
#   angle (deg)     29.7   28.7   29.2   28.5   28.3   28.1
#   length (um)      8.4   12.2   13.4   15.7   17.4   17.7
#   diameter (um)   12.3   13.8   14.0   14.0   14.1   14.1
# A second sample (--set sample.seed=2; 2 threads, 43 894 steps, 1 400 s in the same slow
# period): P_f 26.2 / 341.7 mN (paper deck 14.7 / 158.2), cone at P_f^max 28.3 deg (spread
# 13.8), 18.3 um, 14.3 um; at 150 mN 27.7 deg, 8.1 um, 11.1 um.
# At 150 mN this block's cone has the paper's shape (29.7 deg, 8.4 um, 12.3 um); the paper
# deck's at the same load: 33.0 deg, 7.6 um, 16.1 um. So in our model the 20 um block's
# split from its support limits P_f^max; without it, what we miss against the paper's
# Table 5 is the cone length.
# Velocity and time step on this block (scripts/sweep_indentation --deck
# decks/indentation_thick.yaml --velocities 0.3,1,3 --elements none --time-steps 0.5
# --threads 2, then --velocities 0.3,1 --seeds 2; fast period, 2 threads):
#   setting (seed)           steps   wall s  P_f^min  P_f^max    angle   length diameter
#   0.3 m/s (1)            134 395    1 741     18.9    321.7     28.8     17.7     14.3
#   0.3 m/s (2)            132 948    1 772     26.0    317.8     28.9     18.2     13.7
#   1 m/s (1)               43 468      599     18.8    351.8     28.2     17.5     14.8
#   1 m/s (2)               43 894      583     26.2    341.7     28.3     18.3     14.3
#   3 m/s (1)               17 037      249     18.7    392.1     28.0     18.9     15.6
#   1 m/s, 1.5e-11 s (1)    88 878    1 225     18.8    352.6     28.6     17.6     13.9
# (mN, deg, um.) At the paper's 0.3 m/s P_f^max is 321.7 and 317.8 mN (the paper's
# simulation: 320 mN). Against it, 1 m/s keeps the answer by the sweep's rule, though
# closer to the edge than in the quick scene: bias on seeds 1 and 2 P_f^min +0.0 +- 0.7 %,
# P_f^max +8.4 +- 0.9 %, angle -0.6 +- 0.0 deg, 3.0 times faster (quick scene, 12 samples:
# -3.4 +- 3.3 % on P_f^max). 3 m/s does not (P_f^max +21.9 % on seed 1). The paper's time
# step 1.5e-11 s moves nothing that matters (3e-11 s against it: P_f^min 0.0 %, P_f^max
# -0.2 %, angle -0.4 deg) and doubles the wall time. So the deck keeps the paper deck's
# 1 m/s and 3e-11 s; its P_f^max reads about 8 % high against 0.3 m/s.
include: [indentation_paper.yaml]
title: spherical indentation (paper scene, 30 um thick block)
sample:
  size: ["40 um", "30 um", "40 um"]
  elements: 120000

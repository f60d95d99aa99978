# Benchmark deck (scripts/bench): an hcp lattice block of 78 131 elements and 452 434
# beams, its -y face held and its +y face pushed down at 1 m/s (a deterministic load).
title: benchmark lattice
sample:
  source: lattice
  shape: box
  size: ["40 um", "38 um", "38 um"]
  lattice: hcp
  spacing: "1 um"
  bonding: cutoff
beam:
  young_modulus: "72.5 GPa"
  radius_ratio: 0.5
boundary:
  - name: base
    region: face
    face: -y
    thickness: "0.6 um"
    fix: [x, y, z]
  - name: push
    region: face
    face: +y
    thickness: "0.6 um"
    velocity: [0, "-1 m/s", 0]
stop:
  max_steps: 200
output:
  curve_every: 100
  curves: [step, time]
  fields: false

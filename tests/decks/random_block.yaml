# Small random close packed block with Delaunay bonds (sample save/load round trip test).
title: random block
include: [../../decks/materials/silica.yaml]
sample:
  source: random
  shape: box
  size: ["8 um", "8 um", "8 um"]
  elements: 1500
  bonding: delaunay
  seed: 7
boundary:
  - name: base
    region: face
    face: -y
    thickness: "0.5 um"
    fix: [x, y, z]
  - name: push
    region: face
    face: +y
    thickness: "0.5 um"
    velocity: [0, "-0.5 m/s", 0]
stop:
  max_steps: 100
output:
  curve_every: 10
  curves: [step, time, kinetic_energy, elastic_energy, "group_force:base"]
  fields: false

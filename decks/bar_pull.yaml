# Small demonstration deck: a bonded hcp lattice bar (1 239 elements, 6 197 beams) clamped at
# x = 0, pulled along +x at 2 m/s for 20 ns, then released: the bar rings freely.
# Shows the core working end to end (deck, lattice, beams, boundary groups, velocity
# Verlet, CSV, HDF5 + XDMF, summary). Finishes in a few seconds.
title: lattice bar pulled and released

sample:
  source: lattice
  shape: box
  size: ["30 um", "6 um", "6 um"]
  lattice: hcp
  spacing: "1 um"
  bonding: cutoff
  bond_cutoff: 1.1

material:
  density: "2200 kg/m^3"

beam:
  young_modulus: "72.5 GPa"
  poisson_ratio: 0.3
  radius_ratio: 0.5

integrator:
  time_step: auto
  damping: none

boundary:
  - name: clamp
    region: face
    face: -x
    thickness: "0.6 um"
    fix: [x, y, z]
    fix_rotation: [x, y, z]
  - name: grip
    region: face
    face: +x
    thickness: "0.6 um"
    velocity: ["2 m/s", 0, 0]
    release_time: "20 ns"

stop:
  max_steps: 20000

output:
  curve_every: 100
  field_every: 5000
  curves: [step, time, kinetic_energy, elastic_energy, broken_beams,
           "group_force:clamp", "group_displacement:grip"]

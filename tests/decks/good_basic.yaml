title: "basic deck: units, includes, groups"
include:
  - good_fragment_beam.yaml
sample:
  source: lattice
  shape: box
  size: [20 um, 10um, "5 µm"]
  spacing: 1 um
  seed: 7
  bonding: cutoff
beam:
  radius_ratio: 0.5          # the deck wins over the include
integrator:
  time_step: 1.5e-11 s
  damping: local
  alpha: 0.05
boundary:
  - name: bottom
    region: face
    face: -y
    thickness: 1 um
    fix: [y]
    breakable: false
  - name: top
    region: box
    min: [0, 9 um, 0]
    max: [20 um, 10 um, 5 um]
    velocity: [0, -0.3 m/s, 0]
    fix_rotation: all
    release_time: 2 ns
  - name: spin
    region: cylinder
    axis: [2, 0, 0]
    radius: 2 um
    rotation_axis: [0, 0, 3]
    angular_rate: 5 rad/s
    force: [0, 200 mN, 0]
indenter:
  enabled: true
  radius: 10 um
stop:
  max_steps: 5000
  max_travel: 0.5 um
output:
  curves: [step, time, "group_force:top", group_displacement:bottom]
  fields: false

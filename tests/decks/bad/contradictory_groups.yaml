sample:
  size: [4 um, 4 um, 4 um]
  spacing: 1 um
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
boundary:
  - name: top
    region: face
  - name: grip
    region: box
    min: [0, 0, 0]
  - name: top
    region: box
    min: [0, 3 um, 0]
    max: [4 um, 2 um, 4 um]
    velocity: [0, -1 m/s, 0]
    fix: [y]
  - name: shaft
    region: cylinder
    axis: [0, 0, 0]
    angular_rate: 1 rad/s
    fix_rotation: all
output:
  curves: [step, "group_force:top", "group_force:middle"]

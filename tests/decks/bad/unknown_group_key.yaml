# unknown keys inside a list item and an empty required value
sample:
  size: [4 um, 4 um, 4 um]
  spacing: 1 um
beam:
  young_modulus:
  radius_ratio: 0.5
boundary:
  - name: grip
    region: all
    veloctiy: [1, 0, 0]
output:
  curves: [step, kinetic_energie]

# wrong YAML types: a string where a list, a map where a list, a list where a number
sample:
  size: big
  spacing: [1, 2]
  list:
    elements:
      - [0, 0, 1 um]
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
boundary:
  name: bottom
indenter:
  enabled: maybe
stop:
  max_steps: 10.5

# explicit list: a zero radius, beam indices out of range (one just past the end) or equal
sample:
  source: list
  list:
    elements:
      - [0, 0, 0, 1 um]
      - [2 um, 0, 0, 1 um]
      - [6 um, 0, 0, 0]
    beams:
      - [0, 1]
      - [1, 1]
      - [2, 7]
      - [0, -1]
      - [0, 3]
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5

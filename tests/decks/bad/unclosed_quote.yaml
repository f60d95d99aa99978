# A quoted title that is never closed: yaml-cpp would read the rest of the file into it
# (the beam section would vanish without a word).
sample:
  source: lattice
  spacing: 1 um
title: "unclosed
beam:
  young_modulus: 80 GPa

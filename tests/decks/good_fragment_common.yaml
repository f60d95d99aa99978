# Fragment included by good_fragment_beam.yaml (nested include).
material:
  density: 2.2 g/cm^3
beam:
  poisson_ratio: 0.25
  young_modulus: 1 GPa   # overridden by the including fragment

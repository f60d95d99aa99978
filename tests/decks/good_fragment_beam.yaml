# Fragment included by good_basic.yaml: beam and failure parameters.
include: [good_fragment_common.yaml]
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.6
failure:
  criterion: hydrostatic
  hydrostatic_threshold: 64 MPa

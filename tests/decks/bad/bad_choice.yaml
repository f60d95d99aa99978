sample:
  size: [4 um, 4 um, 4 um]
  spacing: 1 um
  bonding: voronoi
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
failure:
  criterion: hydrostatik
  hydrostatic_threshold: 64 MPa
boundary:
  - name: g
    region: face
    face: y
    thickness: 1 um
    fix: [x, w]

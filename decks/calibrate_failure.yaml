# Failure calibration of silica (paper section 5, Fig. 8; DESIGN.md 4): the tensile test of
# decks/tensile.yaml (its cylinder of 10 000 elements, loading at 1e4 /s, the calibrated beam
# parameters of materials/silica.yaml) run to failure on the 4 calibration samples (seeds
# 1-4, those of the elastic calibration; the validation of scripts/validate_table1 uses
# 21-24) at 4 hydrostatic thresholds; the tensile strength is fitted linearly against the
# threshold and solved for 50 MPa. The beam parameters are kept (calibrate.elastic: false);
# the failure section of materials/silica.yaml is written anew:
#   granosim calibrate decks/calibrate_failure.yaml --threads 2
# (about a minute on 2 cores here; scripts/validate_table1 --calibrate runs this and draws
# the fit). The thresholds bracket the solution: 24 MPa gives about 36 MPa of strength,
# 36 MPa about 53 MPa.
include: [tensile.yaml]
title: silica failure calibration
sample:
  seed: 1
failure:
  criterion: hydrostatic
calibrate:
  elastic: false
  failure: true
  seeds: 4
  strength: "50 MPa"
  threshold_min: "24 MPa"
  threshold_max: "36 MPa"
  threshold_count: 4
  output: materials/silica.yaml
output:
  fields: false

# Calibrated micro parameters (granosim 0.1.0, 2026-12-12).
# Made by: granosim calibrate decks/calibrate_silica.yaml --out out/calibrate_silica --threads 1 --set calibrate.output=decks/materials/silica.yaml --set calibrate.radius_ratio_min=0.6 --set calibrate.radius_ratio_max=0.8
# 4 samples of 10000 elements; targets E_M = 7.25e+10 Pa, nu_M = 0.17
# Measured with these values: E_M = 7.25e+10 +- 7.87413e+07 Pa, nu_M = 0.170056 +- 0.000311195
beam:
  young_modulus: 98673414023.019058
  poisson_ratio: 0.29999999999999999
  radius_ratio: 0.68428754657996471
# Failure calibration (paper section 5, Fig. 8), made by:
#   scripts/validate_table1 --calibrate --cal-seeds 1,2,3,4 --thresholds 24,28,32,36 --elements 10000
# decks/tensile.yaml to failure (strain rate 1e4 /s) on 4 samples of 10000 elements (seeds 1,2,3,4) at thresholds 24,28,32,36 MPa:
# strength = 1.6722 x threshold + 0.286 MPa (R^2 0.999), solved for 50 MPa; per-sample spread of the solution 0.10 MPa.
# Element stress sigma_i = 1/(2 Omega_i) sum sym(r x f), Omega_i = sphere volume / volume
# fraction (failure.volume: fraction): its volume average is the macroscopic stress, so
# tr(sigma_i)/3 averages sigma/3 in uniaxial tension. The paper's 64 MPa belongs to
# its own convention for Omega_i and eq. 2 and is not comparable number for number.
failure:
  criterion: hydrostatic
  hydrostatic_threshold: 2.97295e+07

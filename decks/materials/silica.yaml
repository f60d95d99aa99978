# Calibrated micro parameters (granosim 0.1.0, 2026-12-13).
# Made by: granosim calibrate decks/calibrate_silica.yaml --out out/calibrate_silica --threads 2 --set calibrate.output=decks/materials/silica.yaml --set calibrate.radius_ratio_min=0.65 --set calibrate.radius_ratio_max=0.85 --set calibrate.poisson_tolerance=0.0002
# 4 samples of 10000 elements; targets E_M = 7.25e+10 Pa, nu_M = 0.17
# Measured with these values: E_M = 7.25e+10 +- 1.1513e+08 Pa, nu_M = 0.170052 +- 0.000220902
beam:
  young_modulus: 80188740238.371964
  poisson_ratio: 0.29999999999999999
  radius_ratio: 0.70887663963423209
# Failure calibration (paper section 5, Fig. 8; granosim 0.1.0, 2026-12-14), made by:
#   granosim calibrate decks/calibrate_failure.yaml --threads 2
# tensile runs to failure (strain rate 10000 /s) on 4 samples of 10000 elements (seeds 1-4) at thresholds 24, 28, 32, 36 MPa:
# strength = 1.4494 x threshold + 1.132 MPa (R^2 0.988), solved for 50 MPa; per-sample spread of the solution 0.62 MPa.
# Element stress sigma_i = 1/(2 Omega_i) sum sym(r x f), Omega_i = sphere volume /
# volume fraction (failure.volume: fraction): its volume average is the macroscopic
# stress, so tr(sigma_i)/3 averages sigma/3 in uniaxial tension. The paper's 64 MPa
# belongs to its own convention for Omega_i and eq. 2: not comparable number for number.
failure:
  criterion: hydrostatic
  hydrostatic_threshold: 3.37153e+07

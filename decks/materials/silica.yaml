# Calibrated micro parameters (granosim 0.1.0, 2026-12-12).
# Made by: granosim calibrate decks/calibrate_silica.yaml --out out/calibrate_silica --threads 1 --set calibrate.output=decks/materials/silica.yaml --set calibrate.radius_ratio_min=0.6 --set calibrate.radius_ratio_max=0.8
# 4 samples of 10000 elements; targets E_M = 7.25e+10 Pa, nu_M = 0.17
# Measured with these values: E_M = 7.25e+10 +- 7.87413e+07 Pa, nu_M = 0.170056 +- 0.000311195
beam:
  young_modulus: 98673414023.019058
  poisson_ratio: 0.29999999999999999
  radius_ratio: 0.68428754657996471

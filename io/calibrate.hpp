// `granosim calibrate` (DESIGN.md 4): fit the beam parameters to macroscopic targets.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "core/state/config.hpp"
#include "io/runner.hpp"

namespace granosim {

// A root of f by regula falsi, Illinois variant: f(a) = fa and f(b) = fb of opposite signs (or
// one of them 0) are given; each iteration evaluates f once at the secant point of the
// bracket, keeps the sign change, and halves the stored value at the end that stayed put two
// iterations running (plain regula falsi stalls there on a convex f). Stops when |f| <=
// tolerance or after max_iterations evaluations; x is then the last point evaluated.
struct RootResult {
  double x = 0.0, fx = 0.0;
  std::int64_t evaluations = 0;
  bool converged = false;
};
RootResult illinois_root(const std::function<double(double)>& f, double a, double fa, double b,
                         double fb, double tolerance, std::int64_t max_iterations);

// 1. radius_ratio for the target ν_M (ν_M does not depend on E_μ): regula falsi on the mean
//    over `calibrate.seeds` samples; 2. E_μ rescaled exactly for the target E_M (every beam
//    stiffness is proportional to E_μ); 3. optionally σ_f^hyd for the target strength from a
//    linear fit of tensile failure stress against the threshold (paper Fig. 8).
// Writes OUT/calibration.csv, OUT/summary.yaml and the YAML fragment (calibrate.output or
// OUT/material.yaml). Unreachable targets and too-small samples are UserErrors. Returns 0,
// or 4 when ν_M missed calibrate.poisson_tolerance after calibrate.max_iterations (the
// fragment is written with the last iterate and a "# NOT CONVERGED" line). Progress lines on
// stdout unless opt.quiet; notes and warnings on stderr.
int calibrate_config(const RunConfig& config, const std::string& deck_path,
                     const std::string& command_line, const RunOptions& opt);

}  // namespace granosim

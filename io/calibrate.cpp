#include "io/calibrate.hpp"

#include <omp.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "core/sample/sample.hpp"
#include "core/scene/mechanical_test.hpp"
#include "core/state/error.hpp"
#include "io/csv.hpp"
#include "io/runner.hpp"
#include "io/summary.hpp"

namespace granosim {

namespace fs = std::filesystem;

namespace {

// Why a calibration run gave nothing to fit: the run stopped (stop.max_steps,
// stop.max_time) before the test's first record, or a failure run stopped before failing.
std::string stopped_early(const TestResult& r, const std::string& what, const std::string& before) {
  return "stop: " + what + " stopped (" + r.stop_reason + ") after " + std::to_string(r.records) +
         " test records, " + before + "; raise stop.max_steps or stop.max_time";
}

std::string not_failed(const TestResult& r, const RunConfig& c) {
  if (r.stop_reason != "test_max_strain")
    return stopped_early(r, "a failure run", "before the sample failed");
  char line[160];
  std::snprintf(line, sizeof line,
                "test.max_strain: a failure run reached max_strain %g without failing; raise it",
                c.test.max_strain);
  return line;
}

// A progress line on stdout, unless --quiet.
template <class... A>
void say(bool quiet, const char* fmt, A... args) {
  if (quiet) return;
  std::printf(fmt, args...);
  std::fflush(stdout);
}

struct Stat {
  double mean = 0.0, std = 0.0;
};

Stat stat(const std::vector<double>& v) {
  Stat s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.std += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(s.std / static_cast<double>(v.size() - 1)) : 0.0;
  return s;
}

struct Elastic {
  Stat young, poisson;
};

class Calibrator {
 public:
  Calibrator(const RunConfig& config, const std::string& dir, bool quiet)
      : config_(config), dir_(dir), quiet_(quiet) {
    const auto& cb = config.calibrate;
    for (std::int64_t k = 0; k < cb.seeds; ++k) {
      SampleSpec spec = config.sample;
      spec.seed = config.sample.seed + static_cast<std::uint64_t>(k);
      say(quiet_, "calibrate: building sample %lld/%lld (seed %llu)\n",
          static_cast<long long>(k + 1), static_cast<long long>(cb.seeds),
          static_cast<unsigned long long>(spec.seed));
      std::uint64_t seed = spec.seed;
      samples_.push_back(obtain_sample(spec, seed));
      seeds_.push_back(seed);
      // One file, lattice or list is one sample: the seed does not change it (more copies
      // would cost their runs and give a spread of exactly 0).
      if (spec.source != SampleSource::random) {
        if (cb.seeds > 1)
          say(quiet_, "calibrate: sample.source is not random: one sample, not %lld\n",
              static_cast<long long>(cb.seeds));
        break;
      }
    }
    const auto n = samples_.front().report.elements;
    if (n < 1000) {
      throw UserError("sample.elements: " + std::to_string(n) +
                      " elements are too few for transferable micro parameters: calibration "
                      "needs at least 1000 (the paper's results are stable above 10 000)");
    }
    if (n < 10000) {
      std::fprintf(stderr,
                   "calibrate: note: %lld elements; the paper's parameters are stable above "
                   "10 000, expect a few %% of sample-size bias\n",
                   static_cast<long long>(n));
    }
  }

  Elastic elastic(double ratio, double young) {
    RunConfig c = config_;
    c.beam.radius_ratio = ratio;
    c.beam.young_modulus = young;
    c.failure.criterion = CriterionKind::none;
    c.test.method = LoadingMethod::relaxation;
    std::vector<double> e, nu;
    for (const auto& s : samples_) {
      const TestResult r = run_mechanical_test(s, c);
      if (!std::isfinite(r.young_modulus) || !std::isfinite(r.poisson_ratio))
        throw UserError(stopped_early(r, "an elastic run", "before a modulus could be fitted"));
      if (r.unconverged > 0)
        std::fprintf(stderr,
                     "calibrate: warning: %lld increments did not reach equilibrium "
                     "(raise test.max_relax_steps)\n",
                     static_cast<long long>(r.unconverged));
      e.push_back(r.young_modulus);
      nu.push_back(r.poisson_ratio);
    }
    Elastic out{stat(e), stat(nu)};
    rows_.push_back({static_cast<double>(rows_.size()), ratio, young, out.young.mean,
                     out.young.std, out.poisson.mean, out.poisson.std, 0.0, 0.0, 0.0});
    say(quiet_, "  radius_ratio %.6f, E_mu %.6g Pa -> E_M %.6g +- %.3g Pa, nu_M %.5f +- %.5f\n",
        ratio, young, out.young.mean, out.young.std, out.poisson.mean, out.poisson.std);
    return out;
  }

  Stat strength(double ratio, double young, double threshold) {
    RunConfig c = config_;
    c.beam.radius_ratio = ratio;
    c.beam.young_modulus = young;
    c.failure.criterion = CriterionKind::hydrostatic;
    c.failure.hydrostatic_threshold = threshold;
    c.test.method = LoadingMethod::loading;
    std::vector<double> s;
    for (std::size_t k = 0; k < samples_.size(); ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      const TestResult r = run_mechanical_test(samples_[k], c);
      if (!r.failed) throw UserError(not_failed(r, c));
      s.push_back(r.peak_stress);
      failure_rows_.push_back(
          {threshold, static_cast<double>(seeds_[k]), r.peak_stress,
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()});
    }
    const Stat st = stat(s);
    rows_.push_back({static_cast<double>(rows_.size()), ratio, young, 0, 0, 0, 0, threshold,
                     st.mean, st.std});
    say(quiet_, "  threshold %.6g Pa -> failure stress %.6g +- %.3g Pa\n", threshold, st.mean,
        st.std);
    return st;
  }

  void write_rows() const {
    write_csv_table((fs::path(dir_) / "calibration.csv").string(),
                    {"evaluation", "radius_ratio", "beam_young_modulus_Pa", "young_modulus_Pa",
                     "young_modulus_std_Pa", "poisson_ratio", "poisson_ratio_std",
                     "hydrostatic_threshold_Pa", "failure_stress_Pa", "failure_stress_std_Pa"},
                    rows_);
    if (!failure_rows_.empty())
      write_csv_table((fs::path(dir_) / "calibration_failure.csv").string(),
                      {"hydrostatic_threshold_Pa", "seed", "failure_stress_Pa", "wall_time_s"},
                      failure_rows_);
  }
  // Failure runs: (threshold, seed, failure stress, wall time) per sample and threshold.
  const std::vector<std::vector<double>>& failure_rows() const { return failure_rows_; }
  const std::vector<std::uint64_t>& seeds() const { return seeds_; }
  std::size_t samples() const { return samples_.size(); }
  std::int64_t elements() const { return samples_.front().report.elements; }

 private:
  RunConfig config_;
  std::string dir_;
  bool quiet_;
  std::vector<Sample> samples_;
  std::vector<std::uint64_t> seeds_;
  std::vector<std::vector<double>> rows_;
  std::vector<std::vector<double>> failure_rows_;
};

struct Line {
  double slope = 0.0, intercept = 0.0, r2 = 0.0;
};

// Least-squares line y = slope x + intercept, with its coefficient of determination.
Line fit_line(const std::vector<double>& xs, const std::vector<double>& ys) {
  const Stat sx = stat(xs), sy = stat(ys);
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t k = 0; k < xs.size(); ++k) {
    sxy += (xs[k] - sx.mean) * (ys[k] - sy.mean);
    sxx += (xs[k] - sx.mean) * (xs[k] - sx.mean);
    syy += (ys[k] - sy.mean) * (ys[k] - sy.mean);
  }
  Line l;
  l.slope = sxy / sxx;
  l.intercept = sy.mean - l.slope * sx.mean;
  l.r2 = syy > 0.0 ? sxy * sxy / (sxx * syy) : 1.0;
  return l;
}

// A fragment's text without its failure part (the comment block that starts with
// "# Failure calibration" and the `failure:` section, which this command writes last).
std::string without_failure_section(std::istream& in) {
  std::string out, line;
  while (std::getline(in, line)) {
    if (line.rfind("# Failure calibration", 0) == 0 || line.rfind("failure:", 0) == 0) break;
    out += line + "\n";
  }
  return out;
}

std::string g17(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// Where results will go, checked before the computation (which can take hours): refused now
// if it cannot be made (a regular file in the way, no write permission). Nothing is created
// until the results exist.
void check_target(const fs::path& p, bool directory, const std::string& key) {
  std::error_code ec;
  if (directory ? fs::exists(p, ec) && !fs::is_directory(p, ec) : fs::is_directory(p, ec))
    throw UserError(key + ": '" + p.string() + "' exists and is " +
                    (directory ? "not a directory" : "a directory; expected a file path"));
  // A file is written under its name + ".tmp" first, then renamed.
  if (!directory && fs::is_directory(p.string() + ".tmp", ec))
    throw UserError(key + ": '" + p.string() + ".tmp' (where the file is written before its " +
                    "rename) exists and is a directory; remove it");
  fs::path a = directory ? p : p.parent_path();
  if (a.empty()) a = ".";
  while (!fs::exists(a, ec) && a.has_parent_path() && a.parent_path() != a) a = a.parent_path();
  if (!fs::exists(a, ec)) a = ".";
  if (!fs::is_directory(a, ec))
    throw UserError(key + ": '" + p.string() + "' cannot be made: '" + a.string() +
                    "' is not a directory");
  if (access(a.c_str(), W_OK | X_OK) != 0)
    throw UserError(key + ": '" + p.string() + "' cannot be made: no permission to write in '" +
                    a.string() + "'");
}

}  // namespace

RootResult illinois_root(const std::function<double(double)>& f, double a, double fa, double b,
                         double fb, double tolerance, std::int64_t max_iterations) {
  RootResult r;
  int side = 0;  // which end moved last: −1 b, +1 a
  while (r.evaluations < max_iterations) {
    r.x = (a * fb - b * fa) / (fb - fa);
    r.fx = f(r.x);
    ++r.evaluations;
    if (std::abs(r.fx) <= tolerance) {
      r.converged = true;
      break;
    }
    if (r.fx * fb > 0.0) {
      b = r.x;
      fb = r.fx;
      if (side == -1) fa *= 0.5;
      side = -1;
    } else {
      a = r.x;
      fa = r.fx;
      if (side == 1) fb *= 0.5;
      side = 1;
    }
  }
  return r;
}

int calibrate_config(const RunConfig& config, const std::string& deck_path,
                     const std::string& command_line, const RunOptions& opt) {
  const auto& cb = config.calibrate;
  if (config.test.kind != TestKind::tensile)
    throw UserError("test.type: calibrate runs tensile tests, set test.type: tensile");
  if (cb.failure && !(config.test.strain_rate > 0.0))
    throw UserError("test.strain_rate: calibrate.failure runs tensile tests to failure by "
                    "continuous loading; give test.strain_rate");
  omp_set_num_threads(opt.threads > 0 ? opt.threads : default_threads());
  const auto t0 = std::chrono::steady_clock::now();
  const std::string dir = opt.out_dir.empty() ? default_out_dir(deck_path) : opt.out_dir;
  // The YAML fragment decks include. Both targets are checked before the samples are built
  // (minutes for 10 000-element packings).
  const std::string frag = cb.output.empty() ? (fs::path(dir) / "material.yaml").string()
                                             : cb.output;
  check_target(dir, true, "--out");
  check_target(frag, false, cb.output.empty() ? "--out" : "calibrate.output");
  Calibrator cal(config, dir, opt.quiet);

  // Steps 1–2, or the deck's beam parameters as they are (calibrate.elastic: false).
  const double target_nu = cb.poisson_ratio;
  double ratio = config.beam.radius_ratio, young = config.beam.young_modulus;
  bool nu_ok = true;
  Elastic check;
  if (cb.elastic) {
    // Step 1: radius ratio for the target ν_M (regula falsi, Illinois variant).
    const double E0 = config.beam.young_modulus > 0 ? config.beam.young_modulus : 1e11;
    say(opt.quiet, "calibrate: step 1, radius ratio for nu_M = %.4f\n", target_nu);
    double a = cb.radius_ratio_min, b = cb.radius_ratio_max;
    Elastic ea = cal.elastic(a, E0), eb = cal.elastic(b, E0);
    double fa = ea.poisson.mean - target_nu, fb = eb.poisson.mean - target_nu;
    if (fa * fb > 0.0) {
      std::ostringstream os;
      os << "calibrate.poisson_ratio: the target " << target_nu
         << " is outside what the beams give with this sample: nu_M = " << ea.poisson.mean
         << " at radius ratio " << a << " and " << eb.poisson.mean << " at " << b
         << " (widen calibrate.radius_ratio_min/max or change the target)";
      throw UserError(os.str());
    }
    Elastic best;
    const RootResult root = illinois_root(
        [&](double x) {
          best = cal.elastic(x, E0);
          return best.poisson.mean - target_nu;
        },
        a, fa, b, fb, cb.poisson_tolerance, cb.max_iterations);
    ratio = root.x;
    nu_ok = root.converged;
    // Step 2: exact rescaling of E_μ.
    young = E0 * cb.young_modulus / best.young.mean;
    say(opt.quiet, "calibrate: step 2, E_mu = %.6g Pa (rescaled for E_M = %.4g Pa); check:\n",
        young, cb.young_modulus);
    check = cal.elastic(ratio, young);
  } else {
    say(opt.quiet,
        "calibrate: beam parameters of the deck (calibrate.elastic: false): radius_ratio %.6g, "
        "E_mu %.6g Pa\n",
        ratio, young);
  }

  // Step 3: failure threshold. The line is fitted to the mean failure stress at each
  // threshold (every sample runs every threshold, so this is the least-squares line of all
  // the runs); R² and the spread of the per-sample solutions describe the scatter.
  double threshold = 0.0, slope = 0.0, intercept = 0.0, r2 = 0.0;
  Stat per_sample;
  if (cb.failure) {
    say(opt.quiet, "calibrate: step 3, hydrostatic threshold for a %.4g Pa tensile strength\n",
        cb.strength);
    std::vector<double> xs, ys;
    for (std::int64_t k = 0; k < cb.threshold_count; ++k) {
      const double t = cb.threshold_min + (cb.threshold_max - cb.threshold_min) *
                                              static_cast<double>(k) /
                                              static_cast<double>(cb.threshold_count - 1);
      xs.push_back(t);
      ys.push_back(cal.strength(ratio, young, t).mean);
    }
    const Line line = fit_line(xs, ys);
    slope = line.slope;
    intercept = line.intercept;
    threshold = (cb.strength - intercept) / slope;
    // A strength that does not rise with the threshold has no solution to write (a flat or
    // falling line gives an infinite or negative threshold).
    if (!(slope > 0.0) || !std::isfinite(threshold) || !(threshold > 0.0)) {
      std::fprintf(stderr,
                   "granosim: calibrate: the tensile strength does not rise with the hydrostatic "
                   "threshold over [%g, %g] Pa (fitted slope %g, intercept %g Pa, solution %g "
                   "Pa): no threshold to write, the fragment is left as it was (exit code 4); "
                   "widen calibrate.threshold_min/threshold_max or use more samples\n",
                   cb.threshold_min, cb.threshold_max, slope, intercept, threshold);
      return 4;
    }
    std::vector<double> all_x, all_y, solutions;
    for (const auto& row : cal.failure_rows()) {
      all_x.push_back(row[0]);
      all_y.push_back(row[2]);
    }
    r2 = fit_line(all_x, all_y).r2;
    for (const std::uint64_t seed : cal.seeds()) {
      std::vector<double> sx, sy;
      for (const auto& row : cal.failure_rows())
        if (row[1] == static_cast<double>(seed)) {
          sx.push_back(row[0]);
          sy.push_back(row[2]);
        }
      const Line l = fit_line(sx, sy);
      solutions.push_back((cb.strength - l.intercept) / l.slope);
    }
    per_sample = stat(solutions);
    say(opt.quiet,
        "calibrate: failure stress = %.4f x threshold + %.4g Pa (R^2 %.4f) -> threshold %.6g Pa "
        "(per-sample solutions %.4g +- %.3g Pa)\n",
        slope, intercept, r2, threshold, per_sample.mean, per_sample.std);
  }

  std::ostringstream y;
  bool dropped_failure = false;
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
  if (cb.elastic) {
    y << "# Calibrated micro parameters (granosim " << GRANOSIM_VERSION << ", " << date << ").\n"
      << "# Made by: " << command_line << "\n"
      << "# " << cal.samples() << (cal.samples() == 1 ? " sample of " : " samples of ")
      << cal.elements() << " elements; targets E_M = " << cb.young_modulus
      << " Pa, nu_M = " << target_nu << "\n# Measured with these values: E_M = " << check.young.mean
      << " +- " << check.young.std << " Pa, nu_M = " << check.poisson.mean << " +- "
      << check.poisson.std << "\n";
    if (!nu_ok)
      y << "# NOT CONVERGED: nu_M missed the target by more than calibrate.poisson_tolerance ("
        << cb.poisson_tolerance << ") after " << cb.max_iterations
        << (cb.max_iterations == 1 ? " iteration" : " iterations")
        << "; these values are the last iterate (granosim exited with code 4)\n";
    y << "beam:\n  young_modulus: " << g17(young)
      << "\n  poisson_ratio: " << g17(config.beam.poisson_ratio)
      << "\n  radius_ratio: " << g17(ratio) << "\n";
    // A failure threshold belongs to the beam parameters it was fitted with, so the new
    // fragment has none; said (after the fragment is written) when an old one is dropped.
    if (!cb.failure) {
      std::ifstream in(frag);
      for (std::string line; !dropped_failure && std::getline(in, line);)
        dropped_failure = line.rfind("failure:", 0) == 0;
    }
  } else {
    // The beam part as it stands in the fragment (its own calibration's record), or the
    // deck's values when there is no fragment yet.
    std::ifstream in(frag);
    std::string kept = in ? without_failure_section(in) : "";
    if (!kept.empty() && (kept.find("  young_modulus: " + g17(young) + "\n") == std::string::npos ||
                          kept.find("  radius_ratio: " + g17(ratio) + "\n") == std::string::npos))
      throw UserError("calibrate.output: " + frag +
                      ": its beam section is not the deck's beam parameters that the failure "
                      "runs used (radius_ratio " +
                      g17(ratio) + ", young_modulus " + g17(young) +
                      "); write the failure calibration into another fragment, or calibrate "
                      "the elastic part first");
    if (kept.empty())
      kept = "# Beam parameters as given by " + deck_path + " (calibrate.elastic: false).\n" +
             "beam:\n  young_modulus: " + g17(young) +
             "\n  poisson_ratio: " + g17(config.beam.poisson_ratio) +
             "\n  radius_ratio: " + g17(ratio) + "\n";
    y << kept;
  }
  if (cb.failure) {
    char line[512];
    std::string thresholds;
    for (std::int64_t k = 0; k < cb.threshold_count; ++k) {
      const double t = cb.threshold_min + (cb.threshold_max - cb.threshold_min) *
                                              static_cast<double>(k) /
                                              static_cast<double>(cb.threshold_count - 1);
      std::snprintf(line, sizeof line, "%s%g", k ? ", " : "", t / 1e6);
      thresholds += line;
    }
    y << "# Failure calibration (paper section 5, Fig. 8; granosim " << GRANOSIM_VERSION << ", "
      << date << "), made by:\n#   " << command_line << "\n";
    std::snprintf(line, sizeof line,
                  "# tensile runs to failure (strain rate %g /s) on %zu sample%s of %lld "
                  "elements (seeds %llu-%llu) at thresholds %s MPa:\n",
                  config.test.strain_rate, cal.samples(), cal.samples() == 1 ? "" : "s",
                  static_cast<long long>(cal.elements()),
                  static_cast<unsigned long long>(cal.seeds().front()),
                  static_cast<unsigned long long>(cal.seeds().back()), thresholds.c_str());
    y << line;
    std::snprintf(line, sizeof line,
                  "# strength = %.4f x threshold + %.3f MPa (R^2 %.3f), solved for %g MPa; "
                  "per-sample spread of the solution %.2f MPa.\n",
                  slope, intercept / 1e6, r2, cb.strength / 1e6, per_sample.std / 1e6);
    y << line
      << "# Element stress sigma_i = 1/(2 Omega_i) sum sym(r x f), Omega_i = sphere volume /\n"
         "# volume fraction (failure.volume: fraction): its volume average is the macroscopic\n"
         "# stress, so tr(sigma_i)/3 averages sigma/3 in uniaxial tension. The paper's 64 MPa\n"
         "# belongs to its own convention for Omega_i and eq. 2: not comparable number for "
         "number.\n";
    std::snprintf(line, sizeof line, "%.6g", threshold);
    y << "failure:\n  criterion: hydrostatic\n  hydrostatic_threshold: " << line << "\n";
  }
  std::error_code ec;
  const bool dir_is_new = !fs::exists(dir, ec);
  fs::create_directories(dir, ec);
  if (ec) throw UserError(dir + ": cannot create output directory: " + ec.message());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The fragment first: if it cannot be written, no other output is left behind.
  const auto fail = [&](const std::string& what) {
    if (dir_is_new) fs::remove_all(dir, ec);
    throw UserError("calibrate.output: " + frag + ": " + what);
  };
  if (!fs::path(frag).parent_path().empty()) {
    fs::create_directories(fs::path(frag).parent_path(), ec);
    if (ec) fail("cannot create its directory: " + ec.message());
  }
  {
    std::ofstream f(frag + ".tmp");
    f << y.str();
    f.close();
    if (!f) {
      fs::remove(frag + ".tmp", ec);
      fail("cannot write the calibration fragment");
    }
  }
  fs::rename(frag + ".tmp", frag, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(frag + ".tmp", ec);
    fail("cannot write the calibration fragment: " + why);
  }
  cal.write_rows();

  Summary s;
  s.set("deck", deck_path);
  s.set("calibrate.samples", static_cast<std::int64_t>(cal.samples()));
  s.set("calibrate.elements", cal.elements());
  s.set("calibrate.radius_ratio", ratio);
  s.set("calibrate.beam_young_modulus_Pa", young);
  s.set("calibrate.elastic", cb.elastic);
  if (cb.elastic) {
    s.set("calibrate.young_modulus_Pa", check.young.mean);
    s.set("calibrate.young_modulus_std_Pa", check.young.std);
    s.set("calibrate.poisson_ratio", check.poisson.mean);
    s.set("calibrate.poisson_ratio_std", check.poisson.std);
    s.set("calibrate.poisson_converged", nu_ok);
  }
  if (cb.failure) {
    s.set("calibrate.hydrostatic_threshold_Pa", threshold);
    s.set("calibrate.failure_slope", slope);
    s.set("calibrate.failure_intercept_Pa", intercept);
    s.set("calibrate.failure_r2", r2);
    s.set("calibrate.threshold_per_sample_std_Pa", per_sample.std);
  }
  s.set("calibrate.wall_time_s", wall);
  s.set("calibrate.fragment", frag);
  s.write((fs::path(dir) / "summary.yaml").string());
  say(opt.quiet, "calibrate: wrote %s (%.1f s)\n", frag.c_str(), wall);
  if (dropped_failure)
    std::fprintf(stderr,
                 "calibrate: note: %s had a failure section, fitted with the old beam "
                 "parameters; it is not kept, and decks that need a failure threshold refuse "
                 "to run until the failure step (calibrate.elastic: false, calibrate.failure: "
                 "true, as in decks/calibrate_failure.yaml) writes a new one\n",
                 frag.c_str());
  if (!nu_ok) {
    std::fprintf(stderr,
                 "granosim: calibrate: nu_M did not reach the tolerance in %lld iteration%s "
                 "(the fragment says so; exit code 4)\n",
                 static_cast<long long>(cb.max_iterations), cb.max_iterations == 1 ? "" : "s");
    return 4;
  }
  return 0;
}

}  // namespace granosim

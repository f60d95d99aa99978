// Elastic tensile test and calibration (DESIGN.md 3.6 and 4, paper sections 2.2-3):
// exact E_μ scaling, relaxation against slow continuous loading, the calibrated silica
// parameters on a CI-sized sample, and the calibrate/run input errors.
// The samples are random close packed Delaunay cylinders built in-process from the CI deck
// decks/tensile_elastic.yaml (radius 10 um, length 40 um, the calibration's cylinder).
#include <omp.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numeric>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "core/sample/sample.hpp"
#include "core/scene/mechanical_test.hpp"
#include "core/state/error.hpp"
#include "io/calibrate.hpp"
#include "io/csv.hpp"
#include "io/deck.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using namespace granosim;

namespace {

const std::string kSource = GRANOSIM_SOURCE_DIR;
const std::string kDeck = kSource + "/decks/tensile_elastic.yaml";

RunConfig deck_config(const std::vector<std::string>& overrides = {}) {
  return load_deck(kDeck, overrides).config;
}

// The file's budget is for one core: run the simulations on one thread, restore after.
struct OneThread {
  int saved = omp_get_max_threads();
  OneThread() { omp_set_num_threads(1); }
  ~OneThread() { omp_set_num_threads(saved); }
};

// One small cylinder shared by the scaling and loading tests (built once).
const Sample& small_sample() {
  static const Sample s =
      build_sample(deck_config({"sample.elements=1500", "sample.seed=21"}).sample);
  return s;
}

// Calibrated micro parameters: decks/materials/silica.yaml when the calibration has written
// it, else values close to it (a first 10 000-element calibration gave 95.9 GPa and 0.69).
struct Micro {
  double young_modulus = 95.9e9;  // Pa
  double radius_ratio = 0.69;
  std::string source = "provisional values (decks/materials/silica.yaml not written yet)";
  bool from_file = false;
};

Micro calibrated_micro() {
  Micro m;
  const std::string path = kSource + "/decks/materials/silica.yaml";
  if (fs::exists(path)) {
    const YAML::Node y = YAML::LoadFile(path);
    m.young_modulus = y["beam"]["young_modulus"].as<double>();
    m.radius_ratio = y["beam"]["radius_ratio"].as<double>();
    m.source = path;
    m.from_file = true;
  }
  return m;
}

using granosim::test::Cli;
using granosim::test::run_cli;
using granosim::test::slurp;

std::string scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("granosim_test_tensile_" + name);
  fs::remove_all(d);
  return d.string();
}

// granosim calibrate on the elastic tensile deck, one small sample (1 000 elements, one
// seed), with further arguments.
Cli calibrate_small(const std::string& args, const std::string& out) {
  return run_cli("calibrate " + kDeck + " --set sample.elements=1000 --set calibrate.seeds=1 " +
                 args + " --out " + out);
}

// granosim calibrate on decks/calibrate_failure.yaml, the failure step alone, on samples of
// 2 000 elements at the deck's threshold_min and threshold_max (24 and 36 MPa) and `count`
// thresholds between, into the fragment frag.
Cli calibrate_failure_small(const std::string& frag, const std::string& out, int seeds = 1,
                            int count = 2) {
  return run_cli("calibrate " + kSource +
                 "/decks/calibrate_failure.yaml --set sample.elements=2000"
                 " --set calibrate.seeds=" +
                 std::to_string(seeds) +
                 " --set calibrate.threshold_count=" + std::to_string(count) +
                 " --set calibrate.output=" + frag + " --threads 2 --quiet --out " + out);
}

struct FitLine {
  double slope, intercept, r2;
};

// Least-squares line through (xs, ys) and its coefficient of determination.
FitLine least_squares(const std::vector<double>& xs, const std::vector<double>& ys) {
  const double n = static_cast<double>(xs.size());
  const double mx = std::accumulate(xs.begin(), xs.end(), 0.0) / n;
  const double my = std::accumulate(ys.begin(), ys.end(), 0.0) / n;
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t k = 0; k < xs.size(); ++k) {
    sxy += (xs[k] - mx) * (ys[k] - my);
    sxx += (xs[k] - mx) * (xs[k] - mx);
    syy += (ys[k] - my) * (ys[k] - my);
  }
  return {sxy / sxx, my - sxy / sxx * mx, sxy * sxy / (sxx * syy)};
}

}  // namespace

// The radius-ratio search of calibrate step 1 on closed forms (ν_M of a sample is smooth and
// monotone in the ratio, like these).
TEST_CASE("tensile: the Illinois root search converges where plain regula falsi stalls",
          "[tensile][calibrate]") {
  // A line: the first secant point is the root.
  std::vector<double> xs;
  auto line = [&](double x) {
    xs.push_back(x);
    return 2.0 * x - 1.0;
  };
  RootResult r = illinois_root(line, 0.0, -1.0, 2.0, 3.0, 1e-12, 10);
  CHECK(r.converged);
  CHECK(r.evaluations == 1);
  CHECK(r.x == Approx(0.5).epsilon(1e-15));
  CHECK(xs == std::vector<double>{r.x});

  // x^10 − 0.5 on [0, 1]: plain regula falsi keeps b = 1 and creeps up from the left by
  // about 1e-3 per step; the halving of the stale end converges in a few tens.
  const auto convex = [](double x) { return std::pow(x, 10) - 0.5; };
  const double root = std::pow(0.5, 0.1);
  r = illinois_root(convex, 0.0, -0.5, 1.0, 0.5, 1e-12, 100);
  INFO(r.evaluations << " evaluations");
  CHECK(r.converged);
  CHECK(std::abs(r.fx) <= 1e-12);
  CHECK(r.fx == convex(r.x));
  CHECK(r.x == Approx(root).epsilon(1e-11));
  CHECK(r.evaluations <= 20);
  // The same with the roles of the ends swapped (a falling function).
  const RootResult m =
      illinois_root([&](double x) { return -convex(x); }, 0.0, 0.5, 1.0, -0.5, 1e-12, 100);
  CHECK(m.converged);
  CHECK(m.x == Approx(root).epsilon(1e-11));
  CHECK(m.evaluations == r.evaluations);
  // The iterate mirrored: 1 − x with its root at 1 − root.
  const RootResult flip =
      illinois_root([&](double x) { return convex(1.0 - x); }, 0.0, 0.5, 1.0, -0.5, 1e-12, 100);
  CHECK(flip.converged);
  CHECK(flip.x == Approx(1.0 - root).epsilon(1e-11));
  CHECK(flip.evaluations <= 20);

  // Out of iterations: not converged, the last point evaluated returned.
  xs.clear();
  r = illinois_root(
      [&](double x) {
        xs.push_back(x);
        return convex(x);
      },
      0.0, -0.5, 1.0, 0.5, 1e-12, 3);
  CHECK_FALSE(r.converged);
  CHECK(r.evaluations == 3);
  REQUIRE(xs.size() == 3);
  CHECK(r.x == xs.back());
  // Hand iterates: 0.5 (secant of the bracket), then the secant of [0.5, 1]; the third
  // halves f(1) = 0.5 to 0.25 because the right end stayed put twice.
  CHECK(xs[0] == 0.5);
  const double f0 = convex(0.5);
  const double x1 = (0.5 * 0.5 - 1.0 * f0) / (0.5 - f0);
  CHECK(xs[1] == Approx(x1).epsilon(1e-15));
  const double f1 = convex(x1);
  CHECK(xs[2] == Approx((x1 * 0.25 - 1.0 * f1) / (0.25 - f1)).epsilon(1e-15));
}

TEST_CASE("tensile: E_M scales exactly with E_mu, nu_M does not move", "[tensile]") {
  const OneThread one_thread;
  // Every beam stiffness is proportional to E_μ and the automatic time step scales as
  // 1/sqrt(E_μ), so the relaxation visits the same states in scaled time (DESIGN.md 4, step 2).
  const Sample& s = small_sample();
  RunConfig c = deck_config();
  const double e_mu = c.beam.young_modulus;
  const TestResult r1 = run_mechanical_test(s, c);
  c.beam.young_modulus = 2.0 * e_mu;
  const TestResult r2 = run_mechanical_test(s, c);
  INFO("E_M " << r1.young_modulus << " and " << r2.young_modulus << " Pa, nu_M " << r1.poisson_ratio
              << " and " << r2.poisson_ratio);
  CHECK(r1.unconverged == 0);
  CHECK(r2.unconverged == 0);
  CHECK(r1.young_modulus > 0.0);
  CHECK(r2.young_modulus / r1.young_modulus == Approx(2.0).epsilon(5e-4));
  CHECK(std::abs(r2.poisson_ratio - r1.poisson_ratio) < 5e-4);
}

// core/scene/mechanical_test.cpp: the nominal strain never passes test.max_strain (the
// increment that would cross it ends on it; the loading grips stop on it, with a record there
// whatever test.check_interval), and a run stopped before its first record fits nothing (nan,
// not a modulus of 0).
TEST_CASE("tensile: the strain stops at max_strain and a run without records has no modulus",
          "[tensile]") {
  const OneThread one_thread;
  const Sample& s = small_sample();
  const auto strains = [&](const std::vector<std::string>& sets, TestResult& r) {
    std::vector<TestRecord> records;
    r = run_mechanical_test(s, deck_config(sets), &records);
    std::vector<double> out;
    for (const auto& rec : records) out.push_back(rec.strain);
    return out;
  };
  TestResult r;
  CHECK(strains({"test.increment=1e-3", "test.max_strain=1e-4"}, r) == std::vector<double>{1e-4});
  CHECK(r.stop_reason == "test_max_strain");
  CHECK(strains({"test.increment=1.5e-4", "test.max_strain=2e-4", "test.increments=5"}, r) ==
        std::vector<double>{1.5e-4, 2e-4});
  const auto loading = strains({"test.method=loading", "test.strain_rate=1e5",
                                "test.max_strain=3e-4", "test.check_interval=200"},
                               r);
  REQUIRE_FALSE(loading.empty());
  CHECK(loading.back() == 3e-4);  // not the next multiple of 200 steps (4.9e-4)
  CHECK(*std::max_element(loading.begin(), loading.end()) == 3e-4);
  CHECK(r.stop_reason == "test_max_strain");
  CHECK(strains({"stop.max_steps=150"}, r).empty());
  CHECK(r.records == 0);
  CHECK(r.stop_reason == "max_steps");
  CHECK(std::isnan(r.young_modulus));
  CHECK(std::isnan(r.poisson_ratio));
  CHECK(std::isnan(r.modulus));
  CHECK(std::isnan(r.peak_stress));
}

// core/scene/scene.cpp: a boundary group that holds, moves or loads grip elements is refused
// (it fought the grips: E_M read 733 GPa); one that only marks them unbreakable is not.
TEST_CASE("tensile: a boundary group over the grips is refused unless it only marks them",
          "[tensile]") {
  const OneThread one_thread;
  const Sample& s = small_sample();
  for (const char* group :
       {"{name: g, region: all, fix: [x]}", "{name: g, region: all, force: [1e-6, 0, 0]}",
        "{name: g, region: all, velocity: [0, 1e-3, 0]}"}) {
    INFO(group);
    CHECK_THROWS_WITH(run_mechanical_test(s, deck_config({std::string("boundary=[") + group + "]",
                                                          "test.max_strain=1e-4"})),
                      Catch::Contains("boundary[0] (group 'g'): it holds, moves or loads") &&
                          Catch::Contains("elements of the test's grips"));
  }
  CHECK_NOTHROW(
      run_mechanical_test(s, deck_config({"boundary=[{name: g, region: all, breakable: false}]",
                                          "test.max_strain=1e-4"})));
}

// io/calibrate.cpp: a calibration run that stopped before it could be measured says so
// (it read as a Poisson target out of reach, or as a failure run past max_strain).
TEST_CASE("tensile: calibrate names a run stopped by max_steps", "[tensile][cli]") {
  const Cli elastic =
      calibrate_small("--set stop.max_steps=150 --threads 2 --quiet", scratch("calibrate_stopped"));
  INFO(elastic.output);
  CHECK(elastic.code == 2);
  CHECK_THAT(elastic.output,
             Catch::Contains("stop: an elastic run stopped (max_steps) after 0 test "
                             "records, before a modulus could be fitted"));
  const Cli failure = run_cli("calibrate " + kSource +
                              "/decks/calibrate_failure.yaml --set sample.elements=2000"
                              " --set calibrate.seeds=1 --set calibrate.threshold_count=2"
                              " --set stop.max_steps=300 --set calibrate.output=" +
                              scratch("calibrate_failure_stopped.yaml") +
                              " --threads 2 --quiet --out " + scratch("calibrate_failure_stopped"));
  INFO(failure.output);
  CHECK(failure.code == 2);
  CHECK_THAT(failure.output, Catch::Contains("stop: a failure run stopped (max_steps) after "));
  CHECK_THAT(failure.output, Catch::Contains("before the sample failed"));
}

TEST_CASE("tensile: relaxation and slow continuous loading give the same E_M", "[tensile]") {
  const OneThread one_thread;
  const Sample& s = small_sample();
  RunConfig c = deck_config();
  const TestResult relaxed = run_mechanical_test(s, c);

  // Continuous loading with the same local damping up to the same strain. Quasi-static means
  // the load takes many elastic wave transits of the sample: with c_L = sqrt(E/ρ) ≈ 5.7 km/s
  // (72.5 GPa, 2200 kg/m³) one transit of the 40 um length takes t_L ≈ 7 ns, and the strain
  // rate below reaches the strain in kTransits × t_L. E_M is the least-squares slope through
  // the origin over all records, so the start-up transient (a few t_L under the strong local
  // damping) biases it by about (transient)/(loading time). Measured on this sample: 20
  // transits differ from relaxation by 0.16 %, 40 by 0.02 %; 25 keep a margin and the test short.
  constexpr double kTransits = 25.0;
  const double wave_speed = std::sqrt(72.5e9 / c.material.density);
  const double transit = c.sample.shape.length / wave_speed;
  c.test.method = LoadingMethod::loading;
  c.test.max_strain = c.test.increment;
  c.test.strain_rate = c.test.max_strain / (kTransits * transit);
  c.test.check_interval = 50;
  const TestResult loaded = run_mechanical_test(s, c);
  INFO("strain rate " << c.test.strain_rate << " 1/s; E_M relaxation " << relaxed.young_modulus
                      << " Pa, loading " << loaded.young_modulus << " Pa");
  CHECK_FALSE(loaded.failed);
  CHECK(loaded.young_modulus == Approx(relaxed.young_modulus).epsilon(0.01));
}

TEST_CASE("tensile: calibrated silica parameters give E_M and nu_M on a CI-sized sample",
          "[tensile]") {
  const OneThread one_thread;
  const YAML::Node ref = YAML::LoadFile(test::reference_yaml(kSource));
  const double target_e = ref["material"]["young_modulus"].as<double>();
  const double target_nu = ref["material"]["poisson_ratio"].as<double>();
  const Micro m = calibrated_micro();
  // The deck's sample: seed 11, not one of the calibration's seeds 1-4.
  RunConfig c = deck_config();
  if (m.from_file) {  // the CI deck includes the calibration's fragment
    CHECK(c.beam.young_modulus == m.young_modulus);
    CHECK(c.beam.radius_ratio == m.radius_ratio);
  }
  c.beam.young_modulus = m.young_modulus;
  c.beam.radius_ratio = m.radius_ratio;
  const Sample s = build_sample(c.sample);
  const TestResult r = run_mechanical_test(s, c);
  INFO("beam parameters from " << m.source << ": E_mu " << m.young_modulus << " Pa, radius ratio "
                               << m.radius_ratio << "; " << s.report.elements << " elements: E_M "
                               << r.young_modulus << " Pa, nu_M " << r.poisson_ratio);
  CHECK(r.unconverged == 0);
  CHECK(r.young_modulus == Approx(target_e).epsilon(0.03));
  CHECK(r.poisson_ratio == Approx(target_nu).epsilon(0.03));
}

TEST_CASE("tensile: a calibration that misses the nu_M tolerance exits 4 and says so",
          "[tensile][cli]") {
  // One iteration for a tolerance of 1e-6: the last iterate is written, marked, exit code 4.
  const std::string out = scratch("not_converged");
  const Cli r = calibrate_small(
      "--set calibrate.max_iterations=1 --set calibrate.poisson_tolerance=1e-6 --threads 1", out);
  INFO(r.output);
  CHECK(r.code == 4);
  CHECK_THAT(r.output, Catch::Contains("nu_M did not reach the tolerance in 1 iteration "));
  CHECK_THAT(slurp(out + "/material.yaml"),
             Catch::Contains("# NOT CONVERGED") && Catch::Contains("after 1 iteration;"));
  CHECK_THAT(slurp(out + "/summary.yaml"), Catch::Contains("poisson_converged: false"));
  // The fragment names the command that made it, from its subcommand on.
  CHECK_THAT(slurp(out + "/material.yaml"),
             Catch::Contains("\n# Made by: granosim calibrate " + kDeck + " --set "));
}

// A calibration run that blows up ends calibrate like a run (exit 3, the guard's message), and
// with nothing written: its figures would come from a blown-up state.
TEST_CASE("tensile: calibrate stops with exit code 3 on a numerical blow-up", "[tensile][cli]") {
  const std::string out = scratch("calibrate_unstable");
  const Cli r = calibrate_small("--set integrator.safety=0.9 --threads 1 --quiet", out);
  INFO(r.output);
  CHECK(r.code == 3);
  CHECK_THAT(r.output, Catch::Contains("granosim: numerical failure: numerical instability"));
  CHECK_THAT(r.output, Catch::Contains("integrator.safety"));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("tensile: calibrate and run reject impossible requests with exit code 2",
          "[tensile][cli]") {
  SECTION("unreachable Poisson ratio target") {
    const std::string out = scratch("nu");
    const Cli r = calibrate_small(
        "--set calibrate.poisson_ratio=0.45 --set calibrate.radius_ratio_min=0.6"
        " --set calibrate.radius_ratio_max=0.8 --threads 1",
        out);
    INFO(r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("calibrate.poisson_ratio"));
    CHECK_FALSE(fs::exists(out));  // nothing created: the outputs come after the computation
  }
  SECTION("a fragment path that cannot be made is refused before the computation") {
    const std::string out = scratch("frag");
    const std::string blocker = scratch("frag_blocker");
    std::ofstream(blocker) << "a regular file\n";
    for (const std::string& frag : {blocker + "/material.yaml", fs::temp_directory_path().string()}) {
      const Cli r = calibrate_small("--set calibrate.output=" + frag + " --threads 1", out);
      INFO(r.output);
      CHECK(r.code == 2);
      CHECK_THAT(r.output, Catch::Contains("calibrate.output: '" + frag + "'"));
      CHECK_THAT(r.output, !Catch::Contains("step 1"));  // before any tensile run
      CHECK_THAT(r.output, !Catch::Contains("building sample"));  // and before any packing
      CHECK_FALSE(fs::exists(out));
    }
    fs::remove(blocker);
  }
  SECTION("a directory where the fragment is written first, or at the default fragment") {
    // The fragment goes to its name + ".tmp" and is then renamed: a directory there would
    // stop the command only after the tensile runs. So would a directory at the default
    // fragment, out/material.yaml.
    const std::string out = scratch("frag_tmp");
    const std::string frag = scratch("frag_tmp_target") + ".yaml";
    fs::create_directories(frag + ".tmp");
    const Cli r = calibrate_small("--set calibrate.output=" + frag + " --threads 1", out);
    INFO(r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("calibrate.output: '" + frag +
                                         ".tmp' (where the file is written before its rename) "
                                         "exists and is a directory"));
    CHECK_THAT(r.output, !Catch::Contains("building sample"));
    CHECK(fs::is_directory(frag + ".tmp"));
    fs::remove(frag + ".tmp");
    const std::string out2 = scratch("frag_default");
    fs::create_directories(out2 + "/material.yaml");
    const Cli d = calibrate_small("--threads 1", out2);
    INFO(d.output);
    CHECK(d.code == 2);
    CHECK_THAT(d.output, Catch::Contains("--out: '" + out2 +
                                         "/material.yaml' exists and is a "
                                         "directory; expected a file path"));
    CHECK_THAT(d.output, !Catch::Contains("building sample"));
  }
  SECTION("sample too small for transferable parameters") {
    const std::string out = scratch("small");
    const Cli r =
        run_cli("calibrate " + kDeck +
                " --set sample.elements=300 --set calibrate.seeds=1 --threads 1 --out " + out);
    INFO(r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("sample.elements"));
  }
  SECTION("tensile test on a box sample") {
    const std::string out = scratch("box");
    const Cli r = run_cli("run " + kDeck +
                          " --set sample.shape=box --set 'sample.size=[40e-6, 20e-6, 20e-6]'"
                          " --quiet --out " +
                          out);
    INFO(r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("contradictory"));
    CHECK_THAT(r.output, Catch::Contains("test.type"));
    CHECK_FALSE(fs::exists(out));
  }
}

TEST_CASE("tensile: calibrate fits the elastic targets and the failure threshold (CI size)",
          "[tensile][cli]") {
  // The two commands that made decks/materials/silica.yaml, on small samples (one seed):
  // granosim calibrate on decks/tensile_elastic.yaml (steps 1-2) and on
  // decks/calibrate_failure.yaml (step 3 alone, into a copy of the fragment).
  SECTION("elastic: radius ratio for nu_M, E_mu rescaled for E_M") {
    const std::string out = scratch("calibrate_elastic");
    const Cli r = calibrate_small(
        "--set calibrate.radius_ratio_min=0.6 --set calibrate.radius_ratio_max=0.8 --threads 2"
        " --quiet",
        out);
    INFO(r.output);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.output, !Catch::Contains("calibrate: step"));  // --quiet
    const YAML::Node s = YAML::LoadFile(out + "/summary.yaml")["calibrate"];
    CHECK(s["poisson_converged"].as<bool>());
    CHECK(s["poisson_ratio"].as<double>() == Approx(0.17).margin(0.002));  // the tolerance
    // E_mu is rescaled exactly; the check run measures it back within the relaxation's
    // equilibrium tolerance.
    CHECK(s["young_modulus_Pa"].as<double>() == Approx(72.5e9).epsilon(1e-3));
    const YAML::Node m = YAML::LoadFile(out + "/material.yaml")["beam"];
    CHECK(m["radius_ratio"].as<double>() == s["radius_ratio"].as<double>());
    CHECK(m["young_modulus"].as<double>() == s["beam_young_modulus_Pa"].as<double>());
  }
  SECTION("failure: the threshold for 50 MPa, written into the fragment, beam part kept") {
    const std::string out = scratch("calibrate_failure");
    const std::string frag = scratch("calibrate_failure_fragment.yaml");
    fs::copy_file(kSource + "/decks/materials/silica.yaml", frag);
    const auto beam_part = [](const std::string& path) {
      std::ifstream in(path);
      std::string text, line;
      while (std::getline(in, line) && line.rfind("# Failure calibration", 0) != 0)
        text += line + "\n";
      return text;
    };
    const std::string before = beam_part(frag);
    // Two samples (seeds 1 and 2) at three thresholds: 24, 30, 36 MPa.
    const Cli r = calibrate_failure_small(frag, out, 2, 3);
    INFO(r.output);
    REQUIRE(r.code == 0);
    CHECK(beam_part(frag) == before);
    const YAML::Node s = YAML::LoadFile(out + "/summary.yaml")["calibrate"];
    const double threshold = YAML::LoadFile(frag)["failure"]["hydrostatic_threshold"].as<double>();
    CHECK(threshold == Approx(s["hydrostatic_threshold_Pa"].as<double>()).epsilon(1e-5));
    CHECK(threshold > 24e6);  // bracketed by the trial thresholds
    CHECK(threshold < 36e6);
    CHECK(s["failure_slope"].as<double>() * s["hydrostatic_threshold_Pa"].as<double>() +
              s["failure_intercept_Pa"].as<double>() ==
          Approx(50e6));
    std::vector<std::string> cols;
    const auto rows = read_csv(out + "/calibration_failure.csv", cols);
    REQUIRE(rows.size() == 6);  // 3 thresholds x 2 samples, threshold by threshold
    REQUIRE(cols == std::vector<std::string>{"hydrostatic_threshold_Pa", "seed",
                                             "failure_stress_Pa", "wall_time_s"});
    for (std::size_t k = 0; k < rows.size(); ++k) {
      CHECK(rows[k][0] == Approx(24e6 + 6e6 * static_cast<double>(k / 2)).epsilon(1e-12));
      CHECK(rows[k][1] == static_cast<double>(1 + k % 2));  // the deck's seed, then the next
    }
    // The written line is the least-squares line of the mean strength at each threshold,
    // R² that of all the runs, the spread that of the per-sample solutions for 50 MPa.
    std::vector<double> tx, mean_y, all_x, all_y, solutions;
    for (std::size_t k = 0; k < rows.size(); k += 2) {
      tx.push_back(rows[k][0]);
      mean_y.push_back(0.5 * (rows[k][2] + rows[k + 1][2]));
    }
    for (const auto& row : rows) {
      all_x.push_back(row[0]);
      all_y.push_back(row[2]);
    }
    for (std::size_t seed = 0; seed < 2; ++seed) {
      std::vector<double> sx, sy;
      for (std::size_t k = seed; k < rows.size(); k += 2) {
        sx.push_back(rows[k][0]);
        sy.push_back(rows[k][2]);
      }
      const FitLine l = least_squares(sx, sy);
      solutions.push_back((50e6 - l.intercept) / l.slope);
    }
    const FitLine mean_line = least_squares(tx, mean_y);
    CHECK(s["failure_slope"].as<double>() == Approx(mean_line.slope).epsilon(1e-12));
    CHECK(s["failure_intercept_Pa"].as<double>() ==
          Approx(mean_line.intercept).epsilon(1e-9).margin(1.0));
    const FitLine all = least_squares(all_x, all_y);
    CHECK(s["failure_r2"].as<double>() == Approx(all.r2).epsilon(1e-12));
    CHECK(all.r2 != Approx(mean_line.r2).epsilon(1e-6));  // the two R² differ here
    CHECK(s["threshold_per_sample_std_Pa"].as<double>() ==
          Approx(std::abs(solutions[0] - solutions[1]) / std::sqrt(2.0)).epsilon(1e-9));
    CHECK(s["samples"].as<int>() == 2);
    CHECK_THAT(slurp(frag), Catch::Contains("(seeds 1-2) at thresholds 24, 30, 36 MPa"));
    // A fragment whose beam part is not the deck's beam is refused, and left as it was.
    std::ofstream(frag) << "beam:\n  young_modulus: 1e11\n  radius_ratio: 0.5\n";
    const Cli bad = calibrate_failure_small(frag, scratch("calibrate_failure_bad"));
    CHECK(bad.code == 2);
    CHECK_THAT(bad.output, Catch::Contains("is not the deck's beam parameters"));
    CHECK(beam_part(frag) == "beam:\n  young_modulus: 1e11\n  radius_ratio: 0.5\n");
  }
}

// The README's two calibration commands in a row, in a copy of decks/ (small samples): the
// elastic step writes a fragment without a failure section (its threshold belonged to the
// old beams) and says so; a run of a deck that needs the threshold is refused until the
// failure step, which needs none from the deck (io/deck.hpp, DeckUse), has written one.
TEST_CASE("tensile: calibrate's elastic step, then its failure step, from the dropped threshold",
          "[tensile][cli]") {
  const std::string dir = scratch("calibrate_chain");
  fs::create_directories(dir);
  fs::copy(kSource + "/decks", dir + "/decks", fs::copy_options::recursive);
  const std::string decks = dir + "/decks", frag = decks + "/materials/silica.yaml";
  REQUIRE(YAML::LoadFile(frag)["failure"]);  // the committed one has a threshold
  const Cli elastic =
      run_cli("calibrate " + decks +
              "/calibrate_silica.yaml --set sample.elements=1000 --set calibrate.seeds=1"
              " --set calibrate.radius_ratio_min=0.6 --set calibrate.radius_ratio_max=0.8"
              " --set calibrate.output=" +
              frag + " --threads 2 --quiet --out " + dir + "/elastic");
  INFO(elastic.output);
  REQUIRE(elastic.code == 0);
  CHECK_THAT(elastic.output, Catch::Contains("had a failure section, fitted with the old beam"));
  const YAML::Node beams = YAML::LoadFile(frag);
  CHECK_FALSE(beams["failure"]);
  const double young = beams["beam"]["young_modulus"].as<double>();

  const Cli refused = run_cli("run " + decks + "/tensile.yaml --out " + dir + "/refused");
  CHECK(refused.code == 2);
  CHECK_THAT(refused.output, Catch::Contains("failure.hydrostatic_threshold: expected a pressure"));
  CHECK_FALSE(fs::exists(dir + "/refused"));
  // calibrate does not read the threshold, whatever its criterion, so a failure-less
  // fragment is no error for it; every other command still needs one.
  CHECK_NOTHROW(load_deck(decks + "/calibrate_failure.yaml", {}, DeckUse::calibrate));
  CHECK_THROWS_WITH(load_deck(decks + "/calibrate_failure.yaml"),
                    Catch::Contains("failure.hydrostatic_threshold"));
  CHECK_NOTHROW(
      load_deck(decks + "/tensile.yaml", {"failure.criterion=rankine"}, DeckUse::calibrate));

  const Cli failure = run_cli("calibrate " + decks +
                              "/calibrate_failure.yaml --set sample.elements=2000"
                              " --set calibrate.seeds=1 --set calibrate.threshold_count=2"
                              " --threads 2 --quiet --out " +
                              dir + "/failure");
  INFO(failure.output);
  REQUIRE(failure.code == 0);
  CHECK_THAT(failure.output, !Catch::Contains("had a failure section"));
  const YAML::Node both = YAML::LoadFile(frag);
  CHECK(both["beam"]["young_modulus"].as<double>() == young);  // the elastic step's beams
  const double threshold = both["failure"]["hydrostatic_threshold"].as<double>();
  CHECK(threshold > 24e6);  // bracketed by the trial thresholds
  CHECK(threshold < 36e6);
  CHECK(load_deck(decks + "/tensile.yaml").config.failure.hydrostatic_threshold == threshold);
}

TEST_CASE("tensile: the committed reference numbers equal the shared ones", "[tensile]") {
  const std::string shared = test::shared_reference(kSource);
  if (!std::filesystem::exists(shared)) {  // a lone clone: only the committed copy exists
    WARN("no " << shared << ": nothing to compare the committed copy with");
    return;
  }
  std::ifstream a(shared), b(kSource + "/tests/reference/andre2013.yaml");
  const std::string sa((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
  const std::string sb((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
  CHECK(sb == sa);
}

// io/calibrate.cpp: what is refused before any sample is built (a test that is not tensile,
// a failure step without a strain rate, an --out that is a regular file), and --threads
// applied first.
TEST_CASE("tensile: calibrate refuses a wrong test, no strain rate and an --out file at once",
          "[tensile][calibrate]") {
  const OneThread one_thread;
  const std::string blocker = scratch("out_is_a_file");
  std::ofstream(blocker) << "a regular file\n";
  RunOptions opt;
  opt.quiet = true;
  opt.threads = 3;
  opt.out_dir = blocker;
  // 300 elements: were a check skipped, the sample's size would be refused instead.
  const RunConfig c = deck_config({"sample.elements=300", "calibrate.seeds=1"});
  const auto error = [&](const RunConfig& config) -> std::string {
    try {
      calibrate_config(config, kDeck, "granosim calibrate", opt);
    } catch (const UserError& e) {
      return e.what();
    }
    return "no error";
  };
  CHECK_THAT(error(c), Catch::Contains("--out: '" + blocker + "' exists and is not a directory"));
  CHECK(omp_get_max_threads() == 3);
  RunConfig bending = c;
  bending.test.kind = TestKind::bending;
  CHECK_THAT(error(bending), Catch::Contains("test.type: calibrate runs tensile tests"));
  RunConfig no_rate = c;
  no_rate.calibrate.failure = true;
  no_rate.test.strain_rate = 0.0;
  CHECK_THAT(error(no_rate), Catch::Contains("test.strain_rate: calibrate.failure runs tensile"));
  fs::remove(blocker);
}

// io/calibrate.cpp: summary.yaml, calibration.csv and the fragment of an elastic calibration
// (two samples, one iteration: not converged, exit code 4) say the same figures, each in its
// place: the check run's means and spreads, the rescaled E_mu, the deck's beam Poisson ratio.
TEST_CASE("tensile: calibrate's summary, calibration.csv and fragment agree (two samples)",
          "[tensile][calibrate]") {
  const OneThread one_thread;
  const std::string out = scratch("calibrate_records");
  const RunConfig c =
      deck_config({"sample.elements=1000", "calibrate.seeds=2", "calibrate.max_iterations=1",
                   "calibrate.poisson_tolerance=1e-6", "calibrate.radius_ratio_min=0.6",
                   "calibrate.radius_ratio_max=0.8", "beam.poisson_ratio=0.25"});
  RunOptions opt;
  opt.quiet = true;
  opt.threads = 1;
  opt.out_dir = out;
  REQUIRE(calibrate_config(c, kDeck, "granosim calibrate audit", opt) == 4);
  const YAML::Node s = YAML::LoadFile(out + "/summary.yaml")["calibrate"];
  std::vector<std::string> cols;
  const auto rows = read_csv(out + "/calibration.csv", cols);
  REQUIRE(cols == std::vector<std::string>{
                      "evaluation", "radius_ratio", "beam_young_modulus_Pa", "young_modulus_Pa",
                      "young_modulus_std_Pa", "poisson_ratio", "poisson_ratio_std",
                      "hydrostatic_threshold_Pa", "failure_stress_Pa", "failure_stress_std_Pa"});
  REQUIRE(rows.size() == 4);  // the two ends, one iterate, the check
  for (std::size_t k = 0; k < rows.size(); ++k) {
    CHECK(rows[k][0] == static_cast<double>(k));
    CHECK(rows[k][7] == 0.0);
    CHECK(rows[k][4] > 0.0);  // two samples: a spread
    CHECK(rows[k][6] > 0.0);
  }
  CHECK(rows[0][1] == 0.6);
  CHECK(rows[1][1] == 0.8);
  const auto& check = rows[3];
  CHECK(s["samples"].as<int>() == 2);
  CHECK(s["elements"].as<std::int64_t>() == 1000);
  CHECK(s["elastic"].as<bool>());
  CHECK_FALSE(s["poisson_converged"].as<bool>());
  CHECK(s["fragment"].as<std::string>() == out + "/material.yaml");
  CHECK(s["radius_ratio"].as<double>() == Approx(rows[2][1]).epsilon(1e-12));
  CHECK(s["radius_ratio"].as<double>() == Approx(check[1]).epsilon(1e-12));
  CHECK(s["beam_young_modulus_Pa"].as<double>() == Approx(check[2]).epsilon(1e-12));
  // Step 2 rescales E_mu by the iterate's E_M.
  CHECK(s["beam_young_modulus_Pa"].as<double>() ==
        Approx(c.beam.young_modulus * 72.5e9 / rows[2][3]).epsilon(1e-12));
  CHECK(s["young_modulus_Pa"].as<double>() == Approx(check[3]).epsilon(1e-12));
  CHECK(s["young_modulus_std_Pa"].as<double>() == Approx(check[4]).epsilon(1e-12));
  CHECK(s["poisson_ratio"].as<double>() == Approx(check[5]).epsilon(1e-12));
  CHECK(s["poisson_ratio_std"].as<double>() == Approx(check[6]).epsilon(1e-12));
  const std::string frag = slurp(out + "/material.yaml");
  CHECK_THAT(frag, Catch::Contains("# Made by: granosim calibrate audit\n"));
  CHECK_THAT(frag, Catch::Contains("# 2 samples of 1000 elements"));
  const YAML::Node m = YAML::LoadFile(out + "/material.yaml")["beam"];
  CHECK(m["poisson_ratio"].as<double>() == 0.25);  // the deck's beam value, not nu_M
  CHECK(m["radius_ratio"].as<double>() == s["radius_ratio"].as<double>());
  CHECK(m["young_modulus"].as<double>() == s["beam_young_modulus_Pa"].as<double>());
}

// io/calibrate.cpp: where the fragment cannot be written after the computation (here its
// folder cannot be made: a name longer than a file system takes, which the checks made before
// the computation do not look at), the new output directory is removed again: nothing is
// left behind.
TEST_CASE("tensile: calibrate leaves no new output directory when its fragment cannot be written",
          "[tensile][calibrate]") {
  const OneThread one_thread;
  const std::string out = scratch("calibrate_unwritable");
  const std::string frag_dir = scratch("calibrate_unwritable_frag");
  fs::create_directories(frag_dir);
  RunConfig c =
      deck_config({"sample.elements=1000", "calibrate.seeds=1", "calibrate.max_iterations=1",
                   "calibrate.radius_ratio_min=0.6", "calibrate.radius_ratio_max=0.8"});
  c.calibrate.output = frag_dir + "/" + std::string(300, 'x') + "/material.yaml";
  RunOptions opt;
  opt.quiet = true;
  opt.threads = 1;
  opt.out_dir = out;
  try {
    calibrate_config(c, kDeck, "granosim calibrate", opt);
    FAIL("no error");
  } catch (const UserError& e) {
    CHECK_THAT(e.what(), Catch::Contains("cannot create its directory"));
  }
  CHECK_FALSE(fs::exists(out));
  CHECK(fs::is_empty(frag_dir));
  fs::remove_all(frag_dir);
}

// io/calibrate.cpp: a sample read from a file is one sample whatever calibrate.seeds says
// (more copies would give a spread of exactly 0).
TEST_CASE("tensile: calibrate on a sample file makes one sample, not calibrate.seeds copies",
          "[tensile][calibrate]") {
  const OneThread one_thread;
  const std::string dir = scratch("calibrate_file_sample");
  fs::create_directories(dir);
  RunOptions made;
  made.quiet = true;
  made.threads = 1;
  made.out_dir = dir;
  REQUIRE(sample_config(deck_config({"sample.elements=1000"}), kDeck, made) == 0);
  RunConfig c =
      deck_config({"sample.elements=1000", "calibrate.seeds=3", "calibrate.max_iterations=1",
                   "calibrate.radius_ratio_min=0.6", "calibrate.radius_ratio_max=0.8"});
  c.sample.source = SampleSource::file;
  c.sample.file = dir + "/sample.h5";
  RunOptions opt;
  opt.quiet = true;
  opt.threads = 1;
  opt.out_dir = dir + "/out";
  calibrate_config(c, kDeck, "granosim calibrate", opt);
  const YAML::Node y = YAML::LoadFile(opt.out_dir + "/summary.yaml")["calibrate"];
  CHECK(y["samples"].as<int>() == 1);
  CHECK(y["young_modulus_std_Pa"].as<double>() == 0.0);
  CHECK_THAT(slurp(opt.out_dir + "/material.yaml"), Catch::Contains("# 1 sample of "));
}

namespace {

std::string g17(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

// io/calibrate.cpp, the failure step alone (calibrate.elastic: false) on one small sample at
// two thresholds: without a fragment the deck's beam parameters are written; an earlier
// failure: section (without its comment block) is replaced, not kept beside the new one; a
// target the fitted line reaches only at a negative threshold has no solution (exit code 4, the
// fragment left as it was).
TEST_CASE("tensile: calibrate's failure step alone: the fragment's beam part and failure section",
          "[tensile][calibrate]") {
  const OneThread one_thread;
  const std::string frag = scratch("failure_alone_fragment.yaml");
  const std::string out = scratch("failure_alone");
  RunConfig c = load_deck(kSource + "/decks/calibrate_failure.yaml",
                          {"sample.elements=1000", "calibrate.seeds=1",
                           "calibrate.threshold_count=2", "calibrate.output=" + frag})
                    .config;
  REQUIRE_FALSE(c.calibrate.elastic);
  RunOptions opt;
  opt.quiet = true;
  opt.threads = 1;
  opt.out_dir = out;
  // No fragment yet: the deck's beam.
  REQUIRE(calibrate_config(c, "failure.yaml", "granosim calibrate failure.yaml", opt) == 0);
  const YAML::Node s = YAML::LoadFile(out + "/summary.yaml")["calibrate"];
  CHECK_FALSE(s["elastic"].as<bool>());
  const std::string text = slurp(frag);
  CHECK_THAT(text, Catch::Contains("# Beam parameters as given by failure.yaml"));
  const YAML::Node f = YAML::LoadFile(frag);
  CHECK(f["beam"]["young_modulus"].as<double>() == c.beam.young_modulus);
  CHECK(f["beam"]["poisson_ratio"].as<double>() == c.beam.poisson_ratio);
  CHECK(f["beam"]["radius_ratio"].as<double>() == c.beam.radius_ratio);
  CHECK(f["failure"]["hydrostatic_threshold"].as<double>() ==
        Approx(s["hydrostatic_threshold_Pa"].as<double>()).epsilon(1e-5));
  std::vector<std::string> cols;
  const auto rows = read_csv(out + "/calibration.csv", cols);
  REQUIRE(rows.size() == 2);  // one row per threshold
  CHECK(rows[0][7] == 24e6);
  CHECK(rows[1][7] == 36e6);
  CHECK(rows[0][8] > 0.0);

  // A fragment with a bare failure: section: replaced.
  const std::string beam = "beam:\n  young_modulus: " + g17(c.beam.young_modulus) +
                           "\n  poisson_ratio: " + g17(c.beam.poisson_ratio) +
                           "\n  radius_ratio: " + g17(c.beam.radius_ratio) + "\n";
  std::ofstream(frag) << beam << "failure:\n  criterion: hydrostatic\n  hydrostatic_threshold: 1\n";
  REQUIRE(calibrate_config(c, "failure.yaml", "granosim calibrate failure.yaml", opt) == 0);
  const std::string again = slurp(frag);
  CHECK(again.rfind(beam, 0) == 0);
  CHECK(again.find("failure:") == again.rfind("failure:"));  // one failure section
  CHECK(again.find("hydrostatic_threshold: 1\n") == std::string::npos);

  // A strength the line reaches at a threshold of -1 MPa only.
  const double slope = s["failure_slope"].as<double>();
  REQUIRE(slope > 0.0);
  RunConfig low = c;
  low.calibrate.strength = s["failure_intercept_Pa"].as<double>() - slope * 1e6;
  CHECK(calibrate_config(low, "failure.yaml", "granosim calibrate failure.yaml", opt) == 4);
  CHECK(slurp(frag) == again);
}

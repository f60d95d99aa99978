// Mechanical tests under continuous loading (DESIGN.md 3.6, paper section 5.2): the loading
// starts from the velocity field of the imposed deformation (no start-up shock), a test
// without cracks never reports failure, and bending grips are axially free so that a cracked
// sample unloads (pure bending), and a CI-sized tensile test with the calibrated silica
// parameters fails near the 50 MPa target. Small cylinders from the failure decks
// (decks/tensile.yaml, decks/bending.yaml: radius 10 um, length 40 um), one thread.
#include <omp.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/sample/sample.hpp"
#include "core/scene/assemble.hpp"
#include "core/scene/mechanical_test.hpp"
#include "core/scene/scene.hpp"
#include "io/deck.hpp"
#include "support.hpp"

using namespace granosim;

namespace {

const std::string kSource = GRANOSIM_SOURCE_DIR;

struct OneThread {
  int saved = omp_get_max_threads();
  OneThread() { omp_set_num_threads(1); }
  ~OneThread() { omp_set_num_threads(saved); }
};

RunConfig small(const std::string& deck, std::vector<std::string> overrides) {
  overrides.push_back("sample.elements=1500");
  overrides.push_back("sample.seed=31");
  overrides.push_back("failure.hydrostatic_threshold=30e6");  // the deck's material may lack it
  return load_deck(kSource + "/decks/" + deck, overrides).config;
}

// Largest |stress − slope·strain| over the records, relative to the largest stress, with the
// least-squares slope through the origin.
double worst_linear_deviation(const std::vector<TestRecord>& rec) {
  double sxx = 0.0, sxy = 0.0, smax = 0.0;
  for (const auto& r : rec) {
    sxx += r.strain * r.strain;
    sxy += r.strain * r.stress;
    smax = std::max(smax, std::abs(r.stress));
  }
  const double slope = sxy / sxx;
  double worst = 0.0;
  for (const auto& r : rec) worst = std::max(worst, std::abs(r.stress - slope * r.strain));
  return worst / smax;
}

// Slopes through the origin of stress and of −lateral strain against strain over the records
// of positive strain, up to (not including) the first above `cap` Pa.
std::pair<double, double> origin_slopes(const std::vector<TestRecord>& rec, double cap) {
  double sxx = 0.0, sxy = 0.0, slat = 0.0;
  for (const auto& r : rec) {
    if (r.strain <= 0.0) continue;
    if (r.stress > cap) break;
    sxx += r.strain * r.strain;
    sxy += r.strain * r.stress;
    slat += r.strain * r.lateral_strain;
  }
  return {sxy / sxx, -slat / sxx};
}

}  // namespace

TEST_CASE("mechanical: elastic loading is smooth from the first step and does not fail",
          "[mechanical]") {
  const OneThread one_thread;
  for (const char* deck : {"tensile.yaml", "bending.yaml", "torsion.yaml"}) {
    // Strain 2e-4 at 1e4 /s: 20 ns, about three wave transits; no criterion, no crack. About
    // 280 steps at the decks' time step (0.25 x the stability estimate): a record every 8.
    const RunConfig c =
        small(deck, {"failure.criterion=none", "test.max_strain=2e-4", "test.check_interval=8"});
    const Sample s = build_sample(c.sample);
    std::vector<TestRecord> rec;
    const TestResult r = run_mechanical_test(s, c, &rec);
    const double dev = worst_linear_deviation(rec);
    INFO(deck << ": " << rec.size() << " records, peak " << r.peak_stress
              << " Pa, worst deviation from linear " << dev);
    CHECK_FALSE(r.failed);
    CHECK(rec.size() > 20);
    // A sample at rest hit by grips at full speed rang at about half the final stress here.
    CHECK(dev < 0.08);
  }
}

TEST_CASE("mechanical: a bent sample that cracks unloads (grips free axially)", "[mechanical]") {
  const OneThread one_thread;
  // With axially fixed grips the cracked section arched between them and the moment kept
  // rising to max_strain; with free grips the moment falls below half its peak.
  const RunConfig c = small("bending.yaml", {"test.max_strain=0.003"});
  const Sample s = build_sample(c.sample);
  std::vector<TestRecord> rec;
  const TestResult r = run_mechanical_test(s, c, &rec);
  INFO("peak " << r.peak_stress << " Pa at strain " << r.peak_strain << ", last strain "
               << rec.back().strain);
  CHECK(r.failed);
  // Unloaded within as much strain again as the peak took (it was 0.5 x max_strain, 0.0015,
  // until the Delaunay default hull_edge_factor went from 1.5 to 2.5: this 1500-element
  // sample, mostly skin, now peaks at strain 0.00101 and falls below half at 0.00170). With
  // the fixed grips the moment was still rising at max_strain, 3 times the peak strain.
  CHECK(rec.back().strain < 2.0 * r.peak_strain);
  CHECK(rec.back().strain < c.test.max_strain);
  CHECK(rec.back().stress < 0.5 * r.peak_stress);
}

TEST_CASE("mechanical: the progress fraction is the share of max_strain reached", "[mechanical]") {
  const OneThread one_thread;
  // Tensile loading to failure: the run stops near strain 0.0007, a quarter of max_strain;
  // the progress line's fraction (and so its ETA) must say so, not the share of max_steps.
  const RunConfig c = small("tensile.yaml", {"test.max_strain=0.003"});
  const Sample s = build_sample(c.sample);
  State st = assemble(s, c.material, c.beam);
  Simulation sim(std::move(st.elements), std::move(st.beams), c);
  setup_scene(sim, s.shape);
  const auto* test = sim.find_stage<MechanicalTestStage>();
  REQUIRE(test != nullptr);
  CHECK(test->progress(sim) == 0.0);
  sim.run();
  REQUIRE(test->result().failed);
  const double last = test->records().back().strain;
  INFO("last strain " << last << ", progress " << test->progress(sim));
  CHECK(test->progress(sim) == Approx(last / c.test.max_strain).epsilon(0.05));
  CHECK(test->progress(sim) < 0.5);

  // The fitted figures of a failed test (mechanical_test.cpp): the peak is the largest
  // recorded stress; E_M and nu_M are fitted over the records before the first above half the
  // peak, and that window matters (the records past the peak would pull E_M down by far more).
  const auto& rec = test->records();
  const TestResult res = test->result();
  const auto peak = std::max_element(
      rec.begin(), rec.end(), [](const auto& a, const auto& b) { return a.stress < b.stress; });
  CHECK(res.peak_stress == peak->stress);
  CHECK(res.peak_strain == peak->strain);
  const auto [E, nu] = origin_slopes(rec, 0.5 * res.peak_stress);
  CHECK(res.young_modulus == Approx(E).epsilon(1e-12));
  CHECK(res.modulus == res.young_modulus);
  CHECK(res.poisson_ratio == Approx(nu).epsilon(1e-12));
  const double everything = origin_slopes(rec, std::numeric_limits<double>::infinity()).first;
  INFO("E_M " << E << " Pa, over all records " << everything << " Pa");
  CHECK(everything < 0.9 * E);
  CHECK(origin_slopes(rec, 0.6 * res.peak_stress).first != Approx(E).epsilon(1e-9));
}

TEST_CASE(
    "mechanical: a CI-sized tensile failure with the calibrated silica parameters is "
    "within 10 % of the target strength",
    "[mechanical][failure]") {
  const OneThread one_thread;
  const YAML::Node ref = YAML::LoadFile(test::reference_yaml(kSource));
  const double target = ref["material"]["tensile_strength"].as<double>();  // 50 MPa
  const YAML::Node material = YAML::LoadFile(kSource + "/decks/materials/silica.yaml");
  REQUIRE(material["failure"]["hydrostatic_threshold"]);  // written by the failure calibration
  const double threshold = material["failure"]["hydrostatic_threshold"].as<double>();
  // decks/tensile.yaml as shipped (it includes the calibrated fragment), on 5 000-element
  // cylinders instead of 10 000, seeds other than the calibration's (1-4) and Table 1's
  // (21-24). Measured (granosim 0.1.0, threshold 33.715 MPa): 51.96 and 49.30 MPa, about
  // 1 s of run each; 2 000 and 3 000 elements gave 46.8-50.4 MPa on seeds 31-33.
  for (const char* seed : {"sample.seed=31", "sample.seed=32"}) {
    const RunConfig c = load_deck(kSource + "/decks/tensile.yaml",
                                  {"sample.elements=5000", seed, "output.fields=false"})
                            .config;
    REQUIRE(c.failure.criterion == CriterionKind::hydrostatic);
    REQUIRE(c.failure.hydrostatic_threshold == threshold);
    const Sample s = build_sample(c.sample);
    const TestResult r = run_mechanical_test(s, c);
    INFO(seed << ": " << s.report.elements << " elements, threshold " << threshold
              << " Pa: strength " << r.peak_stress << " Pa at strain " << r.peak_strain);
    CHECK(r.failed);
    CHECK(r.peak_stress == Approx(target).epsilon(0.10));
  }
}

TEST_CASE(
    "mechanical: elastic bending and torsion moduli match E_M and E_M / (2 (1 + nu_M)) of the "
    "same sample",
    "[mechanical]") {
  // The failure decks' stress formulas (M R / I, 2 T / (pi R^3); grip moments from the grip
  // elements' forces and beam torques) checked against the sample's own tensile E_M and nu_M
  // in the elastic range (threshold out of reach, 6e-4 of surface strain). A 5 000-element
  // cylinder, seed 31. Measured (granosim 0.1.0): E_M 73.4 GPa, nu_M 0.170; bending 74.4 GPa
  // (+1.3 %); torsion 29.9 GPa against 31.4 (-4.7 %; seed 32 -4.2 %). The torsion deficit
  // shrinks as the elements get finer (-2.9 % on 10 000 elements, seed 21): the shear strain
  // is largest in the outer layer of elements, whose packing is looser than the bulk's (the
  // faces' first layer), so the discrete cylinder's polar moment falls a little short of
  // pi R^4 / 2. Hence 3 % for bending and 7 %, from below, for torsion: a wrong factor in a
  // stress formula or in the grip angle fails by far more. (The beam torques on the grip
  // elements are a small part of the grip moment: without them bending read 73.9 GPa and
  // torsion 29.8 GPa, so this case does not check them.)
  const OneThread one_thread;
  const std::vector<std::string> common = {"sample.elements=5000", "sample.seed=31",
                                           "failure.hydrostatic_threshold=1e12",
                                           "test.max_strain=0.0006", "output.fields=false"};
  const auto run = [&](const char* deck) {
    const RunConfig c = load_deck(kSource + "/decks/" + deck, common).config;
    const Sample s = build_sample(c.sample);
    const TestResult r = run_mechanical_test(s, c);
    CHECK_FALSE(r.failed);
    return r;
  };
  const TestResult tensile = run("tensile.yaml");
  const TestResult bending = run("bending.yaml");
  const TestResult torsion = run("torsion.yaml");
  const double shear = tensile.young_modulus / (2.0 * (1.0 + tensile.poisson_ratio));
  INFO("E_M " << tensile.young_modulus << " Pa, nu_M " << tensile.poisson_ratio << ", bending "
              << bending.modulus << " Pa, torsion " << torsion.modulus << " Pa against " << shear
              << " Pa");
  CHECK(tensile.young_modulus == Approx(72.5e9).epsilon(0.03));  // the calibrated silica
  CHECK(bending.modulus == Approx(tensile.young_modulus).epsilon(0.03));
  CHECK(torsion.modulus == Approx(shear).epsilon(0.07));
  CHECK(torsion.modulus < shear);
}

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
#include "core/scene/boundary.hpp"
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

namespace {

// nx x 3 x 3 simple cubic lattice along x, spacing a, centred on the x axis (y, z in
// {-a, 0, a}); the nominal cylinder radius is 1.5 a.
Sample rod(int nx, double a) {
  Sample s;
  auto idx = [](int i, int j, int k) { return static_cast<Index>((i * 3 + j) * 3 + k); };
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        s.position.emplace_back(a * i, a * (j - 1), a * (k - 1));
        s.radius.push_back(0.5 * a);
      }
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        if (i + 1 < nx) s.bonds.push_back({idx(i, j, k), idx(i + 1, j, k)});
        if (j + 1 < 3) s.bonds.push_back({idx(i, j, k), idx(i, j + 1, k)});
        if (k + 1 < 3) s.bonds.push_back({idx(i, j, k), idx(i, j, k + 1)});
      }
  s.report.volume_fraction = 1.0;
  return s;
}

constexpr double kRodA = 2e-6;
constexpr double kRodR = 1.5 * kRodA;

TestSpec rod_spec(TestKind kind, LoadingMethod method) {
  TestSpec t;
  t.kind = kind;
  t.method = method;
  t.grip_thickness = 0.6 * kRodA;  // one layer of element centres at each end
  t.strain_rate = 1e4;
  t.check_interval = 1;
  return t;
}

void set_grip_forces(Simulation& sim, const MechanicalTestStage& t, double left_fx,
                     double right_fx) {
  for (auto& f : sim.el.force) f.setZero();
  for (auto& q : sim.el.torque) q.setZero();
  for (Index i : t.left())
    sim.el.force[static_cast<std::size_t>(i)].x() = left_fx / t.left().size();
  for (Index i : t.right())
    sim.el.force[static_cast<std::size_t>(i)].x() = right_fx / t.right().size();
}

}  // namespace

TEST_CASE(
    "mechanical: tensile record: mean grip load, half imbalance, F / (pi R^2), lateral strain",
    "[mechanical]") {
  // Guards against: load from the right grip only, imbalance without the 1/2, lateral
  // strain over R instead of each element's rho0, tensile grips held laterally.
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  MechanicalTestStage t(sim, rod_spec(TestKind::tensile, LoadingMethod::loading), kRodR);
  for (Index i : t.left()) CHECK(sim.fixed[static_cast<std::size_t>(i)] == 0x01);
  for (Index i : t.right()) CHECK(sim.fixed[static_cast<std::size_t>(i)] == 0x01);
  // The sample pulls the left grip by +3 N and the right one by -1 N: loads 3 and 1.
  set_grip_forces(sim, t, 3.0, -1.0);
  for (auto& p : sim.el.position) {  // lateral expansion by 1e-3
    p.y() *= 1.001;
    p.z() *= 1.001;
  }
  t.after_forces(sim);
  REQUIRE_FALSE(t.records().empty());
  const TestRecord& r = t.records().back();
  CHECK(r.load == Approx(2.0).epsilon(1e-12));
  CHECK(r.imbalance == Approx(1.0).epsilon(1e-12));
  CHECK(r.stress == Approx(2.0 / (std::numbers::pi * kRodR * kRodR)).epsilon(1e-12));
  CHECK(r.lateral_strain == Approx(1e-3).epsilon(1e-9));
}

TEST_CASE("mechanical: bending record: grip moments about the grip centroid, with beam torques",
          "[mechanical]") {
  // Guards against: beam torques left out of the grip moment and moment about the origin
  // instead of the grip centroid. Right grip: torques -1 N m about z and a uniform +y force
  // (no moment about its centroid); left grip: +1 N m. Load 1 N m, stress M R / (pi R^4 / 4).
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  MechanicalTestStage t(sim, rod_spec(TestKind::bending, LoadingMethod::loading), kRodR);
  set_grip_forces(sim, t, 0.0, 0.0);
  const auto nr = static_cast<double>(t.right().size());
  const auto nl = static_cast<double>(t.left().size());
  for (Index i : t.right()) {
    sim.el.torque[static_cast<std::size_t>(i)].z() = -1.0 / nr;
    sim.el.force[static_cast<std::size_t>(i)].y() = 0.5 / nr;
  }
  for (Index i : t.left()) {
    sim.el.torque[static_cast<std::size_t>(i)].z() = 1.0 / nl;
    sim.el.force[static_cast<std::size_t>(i)].y() = -0.5 / nl;
  }
  t.after_forces(sim);
  REQUIRE_FALSE(t.records().empty());
  const TestRecord& r = t.records().back();
  CHECK(r.load == Approx(1.0).epsilon(1e-9));
  CHECK(r.imbalance == Approx(0.0).margin(1e-9));
  CHECK(r.stress == Approx(kRodR / (0.25 * std::numbers::pi * std::pow(kRodR, 4))).epsilon(1e-9));
}

TEST_CASE("mechanical: bending grips move axially under Cundall-damped force", "[mechanical]") {
  // Guards against: grip damping sign. Net axial force F on the right grip (mass M), local
  // damping alpha: v1 = dt F/M (no damping from rest), v2 = v1 + dt F (1 - alpha)/M; after two
  // prescribe calls the grip is shifted by dt (v1 + v2) = dt^2 F/M (3 - alpha).
  RunConfig c = test::basic_config();
  c.integrator.damping = DampingKind::local;
  c.integrator.alpha = 0.5;
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  MechanicalTestStage t(sim, rod_spec(TestKind::bending, LoadingMethod::loading), kRodR);
  double mass = 0.0;
  for (Index i : t.right()) mass += sim.el.mass[static_cast<std::size_t>(i)];
  const double F = 1e-3;
  sim.time = 0.0;  // lambda = 0: no grip rotation
  for (int k = 0; k < 2; ++k) {
    set_grip_forces(sim, t, 0.0, F);
    t.after_forces(sim);
    t.prescribe(sim);
  }
  const auto i = static_cast<std::size_t>(t.right().front());
  const double shift = sim.el.position[i].x() - sim.position0[i].x();
  CHECK(shift == Approx(sim.dt * sim.dt * F / mass * (3.0 - 0.5)).epsilon(1e-9));
}

TEST_CASE("mechanical: a stress drop ends a test only once a beam has broken", "[mechanical]") {
  // Guards against: failure declared on a drop without a crack.
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  MechanicalTestStage t(sim, rod_spec(TestKind::tensile, LoadingMethod::loading), kRodR);
  std::string reason;
  set_grip_forces(sim, t, 10.0, -10.0);
  t.after_forces(sim);
  set_grip_forces(sim, t, 1.0, -1.0);  // 10 % of the peak, no beam broken
  t.after_forces(sim);
  CHECK_FALSE(t.wants_stop(sim, reason));
  sim.beams.intact[0] = 0;
  t.after_forces(sim);
  CHECK(t.wants_stop(sim, reason));
  CHECK(reason == "test_failure");
}

TEST_CASE("mechanical: a loading test stops at exactly max_strain", "[mechanical]") {
  // Guards against: strict lambda > max_strain: lambda = rate t equal to max_strain ends the test.
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  TestSpec spec = rod_spec(TestKind::tensile, LoadingMethod::loading);
  const double t_end = 3e-9;
  spec.max_strain = spec.strain_rate * t_end;
  MechanicalTestStage t(sim, spec, kRodR);
  sim.time = t_end;
  t.prescribe(sim);
  set_grip_forces(sim, t, 0.0, 0.0);
  t.after_forces(sim);
  std::string reason;
  CHECK(t.wants_stop(sim, reason));
  CHECK(reason == "test_max_strain");
}

TEST_CASE("mechanical: relaxation waits for balanced grips and makes the asked increments",
          "[mechanical]") {
  // Guards against: equilibrium without the imbalance check and one increment too many.
  RunConfig c = test::basic_config();
  {
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    TestSpec spec = rod_spec(TestKind::tensile, LoadingMethod::relaxation);
    MechanicalTestStage t(sim, spec, kRodR);
    sim.step = 1;
    set_grip_forces(sim, t, 3.0, -1.0);  // load 2, imbalance 1
    t.after_forces(sim);
    sim.step = 2;
    t.after_forces(sim);  // load settled, grips not balanced
    CHECK(t.records().empty());
    set_grip_forces(sim, t, 2.0, -2.0);
    sim.step = 3;
    t.after_forces(sim);  // balanced, same load
    CHECK(t.records().size() == 1);
  }
  {
    c.integrator.damping = DampingKind::local;
    c.integrator.alpha = 0.7;
    c.stop.max_steps = 100000;
    TestSpec spec = rod_spec(TestKind::tensile, LoadingMethod::relaxation);
    spec.increments = 2;
    spec.check_interval = 10;
    spec.max_relax_steps = 40;
    c.test = spec;
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    auto* t = static_cast<MechanicalTestStage*>(
        sim.add_stage(std::make_unique<MechanicalTestStage>(sim, spec, kRodR)));
    const RunResult res = sim.run();
    CHECK(res.stop_reason == "test_increments");
    CHECK(t->records().size() == 2);
    CHECK(t->records().back().strain == Approx(2 * spec.increment).epsilon(1e-12));
  }
}

// ---- mutation audit: setup checks, start field, relaxation bookkeeping ----

namespace {

// Index of the rod element at layer i, y = a (j - 1), z = a (k - 1).
std::size_t rod_index(int i, int j, int k) { return static_cast<std::size_t>((i * 3 + j) * 3 + k); }

}  // namespace

TEST_CASE("mechanical: grips that leave no gauge or select nothing are refused", "[mechanical]") {
  // Guards against: a gauge of one diameter accepted, one empty grip accepted, a tensile test
  // without lateral-surface elements accepted.
  RunConfig c = test::basic_config();
  {
    // Grips of 2.2 a on a rod 6 a long: 1.6 a between them, under two mean diameters (2 a).
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    TestSpec spec = rod_spec(TestKind::bending, LoadingMethod::loading);
    spec.grip_thickness = 2.2 * kRodA;
    CHECK_THROWS_WITH(MechanicalTestStage(sim, spec, kRodR),
                      Catch::Contains("make the grips thinner"));
    spec.grip_thickness = 1.6 * kRodA;  // 2.8 a between the grips: accepted
    CHECK_NOTHROW(MechanicalTestStage(sim, spec, kRodR));
  }
  {
    // A large element beyond the right end: the right grip's slab holds no centre.
    Sample s = rod(6, kRodA);
    s.position.emplace_back(6.5 * kRodA, 0.0, 0.0);
    s.radius.push_back(2.0 * kRodA);
    Simulation sim = test::make_sim(s, c);
    CHECK_THROWS_WITH(
        MechanicalTestStage(sim, rod_spec(TestKind::bending, LoadingMethod::loading), kRodR),
        Catch::Contains("a grip selects no element"));
  }
  {
    // No centre within a middle part of zero length.
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    TestSpec spec = rod_spec(TestKind::tensile, LoadingMethod::loading);
    spec.middle_fraction = 0.0;
    CHECK_THROWS_WITH(MechanicalTestStage(sim, spec, kRodR),
                      Catch::Contains("test.middle_fraction"));
  }
}

TEST_CASE("mechanical: bending and torsion grips are clamped", "[mechanical]") {
  RunConfig c = test::basic_config();
  for (const TestKind kind : {TestKind::bending, TestKind::torsion}) {
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    MechanicalTestStage t(sim, rod_spec(kind, LoadingMethod::loading), kRodR);
    for (Index i : t.left()) CHECK(sim.fixed[static_cast<std::size_t>(i)] == Simulation::kFixAll);
    for (Index i : t.right()) CHECK(sim.fixed[static_cast<std::size_t>(i)] == Simulation::kFixAll);
    CHECK(sim.fixed[rod_index(2, 1, 1)] == 0);
  }
}

TEST_CASE("mechanical: loading starts from the pure bending and torsion velocity fields",
          "[mechanical]") {
  // Guards against: a wrong curvature rate or deflection sign in the start field. Bending at
  // surface strain rate e' (kappa' = e' / R): a section at xi = x - x_mid turns at kappa' xi
  // about z and the axis deflects at v_y = kappa'/2 (xi^2 - (sep0/2)^2), whose slope is the
  // section's rotation rate. Torsion: a section turns at (e' / R) xi about x.
  RunConfig c = test::basic_config();
  const double rate = 1e4;
  const double sep0 = 5.0 * kRodA;  // one layer of centres per grip, at x = 0 and 5 a
  const double x_mid = 2.5 * kRodA;
  {
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    MechanicalTestStage t(sim, rod_spec(TestKind::bending, LoadingMethod::loading), kRodR);
    const double kr = rate / kRodR;
    for (const int layer : {1, 2, 4}) {
      const std::size_t i = rod_index(layer, 1, 2);  // y = 0, z = a
      const double xi = kRodA * layer - x_mid;
      INFO("layer " << layer);
      CHECK(sim.el.velocity[i].y() ==
            Approx(0.5 * kr * (xi * xi - 0.25 * sep0 * sep0)).epsilon(1e-12));
      CHECK(sim.el.angular_velocity[i].z() == Approx(kr * xi).epsilon(1e-12));
      CHECK(sim.el.velocity[i].x() == 0.0);
      // an element at y = a also moves axially: v_x = -omega_z y
      const std::size_t j = rod_index(layer, 2, 1);
      CHECK(sim.el.velocity[j].x() == Approx(-kr * xi * kRodA).epsilon(1e-12));
    }
  }
  {
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    MechanicalTestStage t(sim, rod_spec(TestKind::torsion, LoadingMethod::loading), kRodR);
    const std::size_t i = rod_index(1, 2, 1);  // x = a, y = a, z = 0
    const double w = rate / kRodR * (kRodA - x_mid);
    CHECK(sim.el.angular_velocity[i].x() == Approx(w).epsilon(1e-12));
    CHECK(sim.el.velocity[i].z() == Approx(w * kRodA).epsilon(1e-12));
    CHECK(sim.el.velocity[i].y() == 0.0);
  }
}

TEST_CASE("mechanical: each relaxation increment moves the interior by the strain step",
          "[mechanical]") {
  // Guards against: the affine guess of an increment built from the total strain instead of
  // the step. Tensile: x - x_mid grows by (1 + increment) per increment; bending: a section
  // at xi on the axis plane turns to kappa xi, kappa = lambda / R.
  RunConfig c = test::basic_config();
  const double x_mid = 2.5 * kRodA;
  {
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    TestSpec spec = rod_spec(TestKind::tensile, LoadingMethod::relaxation);
    spec.increments = 3;
    MechanicalTestStage t(sim, spec, kRodR);
    const std::size_t i = rod_index(1, 0, 0);
    const double d0 = sim.position0[i].x() - x_mid;
    CHECK(sim.el.position[i].x() - x_mid == Approx(d0 * (1 + spec.increment)).epsilon(1e-12));
    for (std::int64_t s = 1; s <= 3 && t.records().empty(); ++s) {
      sim.step = s;
      set_grip_forces(sim, t, 2.0, -2.0);
      t.after_forces(sim);
    }
    REQUIRE(t.records().size() == 1);
    ++sim.step;
    t.prescribe(sim);  // the second increment
    CHECK(sim.el.position[i].x() - x_mid ==
          Approx(d0 * (1 + spec.increment) * (1 + spec.increment)).epsilon(1e-12));
    const std::size_t g = static_cast<std::size_t>(t.right().front());
    CHECK(sim.el.position[g].x() - sim.position0[g].x() ==
          Approx(0.5 * 2 * spec.increment * 5.0 * kRodA).epsilon(1e-12));
  }
  {
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    TestSpec spec = rod_spec(TestKind::bending, LoadingMethod::relaxation);
    spec.increments = 3;
    MechanicalTestStage t(sim, spec, kRodR);
    const std::size_t i = rod_index(1, 1, 2);  // y = 0, z = a
    const double xi = kRodA - x_mid;
    auto turned = [&](double lambda) {
      return sim.el.orientation[i].angularDistance(
          Quat(Eigen::AngleAxisd(lambda / kRodR * xi, Vec3::UnitZ())));
    };
    CHECK(turned(spec.increment) < 1e-12);
    sim.step = 1;
    set_grip_forces(sim, t, 0.0, 0.0);  // no load, balanced: settled
    t.after_forces(sim);
    REQUIRE(t.records().size() == 1);
    sim.step = 2;
    t.prescribe(sim);
    CHECK(turned(2 * spec.increment) < 1e-12);
  }
}

TEST_CASE("mechanical: an unsettled relaxation increment ends at its step budget", "[mechanical]") {
  // Guards against: the budget counted from step 0 instead of the increment's first step, a
  // budget one check late, unconverged increments not counted or flagged converged, the
  // progress of relaxation one increment ahead. Grips loaded 3 and 1 (never balanced); checks
  // every 10 steps, 40 steps per increment: records at step 40 (increment 1 from step 0) and
  // 90 (increment 2 from step 41).
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  TestSpec spec = rod_spec(TestKind::tensile, LoadingMethod::relaxation);
  spec.increments = 3;
  spec.check_interval = 10;
  spec.max_relax_steps = 40;
  MechanicalTestStage t(sim, spec, kRodR);
  CHECK(t.progress(sim) == Approx(spec.increment / spec.max_strain).epsilon(1e-12));
  for (std::int64_t s = 1; s <= 100; ++s) {
    sim.step = s;
    t.prescribe(sim);
    if (s == 41) {  // the second increment started
      CHECK(t.progress(sim) == Approx(1.0 / 3.0).epsilon(1e-12));
    }
    set_grip_forces(sim, t, 3.0, -1.0);
    t.after_forces(sim);
  }
  REQUIRE(t.records().size() == 2);
  CHECK(t.records()[0].step == 40);
  CHECK(t.records()[1].step == 90);
  CHECK_FALSE(t.records()[0].converged);
  CHECK_FALSE(t.records()[1].converged);
  CHECK(t.result().unconverged == 2);
}

TEST_CASE("mechanical: compression after a crack is no failure", "[mechanical]") {
  // Guards against: failure declared without a positive peak (stress < stop_drop x 0).
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  MechanicalTestStage t(sim, rod_spec(TestKind::tensile, LoadingMethod::loading), kRodR);
  sim.beams.intact[0] = 0;
  set_grip_forces(sim, t, -2.0, 2.0);  // the sample pushes both grips out: load -2
  t.after_forces(sim);
  REQUIRE(t.records().size() == 1);
  REQUIRE(t.records().back().stress < 0.0);
  std::string reason;
  CHECK_FALSE(t.wants_stop(sim, reason));
  CHECK_FALSE(t.result().failed);
}

TEST_CASE("mechanical: loading records every check_interval steps", "[mechanical]") {
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  TestSpec spec = rod_spec(TestKind::tensile, LoadingMethod::loading);
  spec.check_interval = 3;
  MechanicalTestStage t(sim, spec, kRodR);
  for (std::int64_t s = 1; s <= 7; ++s) {
    sim.step = s;
    set_grip_forces(sim, t, 1.0, -1.0);
    t.after_forces(sim);
  }
  REQUIRE(t.records().size() == 2);
  CHECK(t.records()[0].step == 3);
  CHECK(t.records()[1].step == 6);
}

TEST_CASE("mechanical: the lateral strain is that of the middle lateral surface", "[mechanical]") {
  // Guards against: lateral elements taken over the whole gauge, or the outer surface tested
  // without the element radius (DESIGN.md 3.6: mean radial strain of the lateral-surface
  // elements in the middle part).
  RunConfig c = test::basic_config();
  {
    // middle_fraction 0.2 of a 6 a rod: |x - 2.5 a| <= 0.6 a, the layers at 2 a and 3 a.
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    TestSpec spec = rod_spec(TestKind::tensile, LoadingMethod::loading);
    spec.middle_fraction = 0.2;
    MechanicalTestStage t(sim, spec, kRodR);
    set_grip_forces(sim, t, 1.0, -1.0);
    for (auto& p : sim.el.position) {
      const double layer = p.x() / kRodA;
      const double e = (layer > 1.5 && layer < 3.5) ? 2e-3 : 1e-3;
      p.y() *= 1.0 + e;
      p.z() *= 1.0 + e;
    }
    t.after_forces(sim);
    REQUIRE(t.records().size() == 1);
    CHECK(t.records()[0].lateral_strain == Approx(2e-3).epsilon(1e-9));
  }
  {
    // Cylinder radius 2 a: the surface band is rho + r >= R - 1.5 r_mean = 1.25 a, which holds
    // the edge (rho = a) and corner (rho = sqrt 2 a) columns.
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    MechanicalTestStage t(sim, rod_spec(TestKind::tensile, LoadingMethod::loading), 2.0 * kRodA);
    set_grip_forces(sim, t, 1.0, -1.0);
    for (auto& p : sim.el.position) {
      const bool corner = p.y() != 0.0 && p.z() != 0.0;
      const double e = corner ? 3e-3 : 1e-3;
      p.y() *= 1.0 + e;
      p.z() *= 1.0 + e;
    }
    t.after_forces(sim);
    REQUIRE(t.records().size() == 1);
    CHECK(t.records()[0].lateral_strain == Approx(2e-3).epsilon(1e-9));
  }
}

TEST_CASE("mechanical: only a tensile test reports E_M and nu_M", "[mechanical]") {
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  MechanicalTestStage t(sim, rod_spec(TestKind::bending, LoadingMethod::loading), kRodR);
  sim.time = 1e-9;
  t.prescribe(sim);  // lambda = 1e-5
  set_grip_forces(sim, t, 0.0, 0.0);
  for (Index i : t.right())
    sim.el.torque[static_cast<std::size_t>(i)].z() = -1.0 / t.right().size();
  for (Index i : t.left()) sim.el.torque[static_cast<std::size_t>(i)].z() = 1.0 / t.left().size();
  t.after_forces(sim);
  REQUIRE(t.records().size() == 1);
  const TestResult r = t.result();
  const double stress = kRodR / (0.25 * std::numbers::pi * std::pow(kRodR, 4));
  CHECK(r.modulus == Approx(stress / 1e-5).epsilon(1e-9));
  CHECK(r.young_modulus == 0.0);
  CHECK(r.poisson_ratio == 0.0);
}

TEST_CASE("mechanical: a test needs a test type and a cylinder sample", "[mechanical]") {
  RunConfig c = test::basic_config();
  const Sample s = rod(6, kRodA);
  CHECK_THROWS_WITH(run_mechanical_test(s, c), Catch::Contains("no mechanical test set"));
  c.test = rod_spec(TestKind::tensile, LoadingMethod::loading);
  ShapeSpec shape;
  shape.kind = ShapeKind::box;
  shape.size = Vec3(6, 3, 3) * kRodA;
  shape.radius = kRodR;
  {
    Simulation sim = test::make_sim(s, c);
    CHECK_THROWS_WITH(setup_scene(sim, shape), Catch::Contains("need a cylinder"));
  }
  shape.kind = ShapeKind::cylinder;
  shape.radius = 0.0;
  {
    Simulation sim = test::make_sim(s, c);
    CHECK_THROWS_WITH(setup_scene(sim, shape), Catch::Contains("need a cylinder"));
  }
  shape.radius = kRodR;
  {
    Simulation sim = test::make_sim(s, c);
    CHECK_NOTHROW(setup_scene(sim, shape));
    CHECK(sim.find_stage<MechanicalTestStage>() != nullptr);
  }
}

TEST_CASE("mechanical: relaxed bending grips follow their free axial motion", "[mechanical]") {
  // Guards against: relaxation grips left where they were while their axial offset moves.
  // Net axial force F on the right grip (mass M), no damping: after one after_forces and one
  // prescribe the grip is shifted by dt^2 F / M, the left one not at all.
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  TestSpec spec = rod_spec(TestKind::bending, LoadingMethod::relaxation);
  spec.check_interval = 1000;
  MechanicalTestStage t(sim, spec, kRodR);
  double mass = 0.0;
  for (Index i : t.right()) mass += sim.el.mass[static_cast<std::size_t>(i)];
  const std::size_t r = static_cast<std::size_t>(t.right().front());
  const std::size_t l = static_cast<std::size_t>(t.left().front());
  const Vec3 r0 = sim.el.position[r], l0 = sim.el.position[l];
  const double F = 1e-3;
  sim.step = 1;
  set_grip_forces(sim, t, 0.0, F);
  t.after_forces(sim);
  sim.step = 2;
  t.prescribe(sim);
  CHECK(sim.el.position[r].x() - r0.x() == Approx(sim.dt * sim.dt * F / mass).epsilon(1e-9));
  CHECK((sim.el.position[r] - r0).tail<2>().norm() < 1e-20);
  CHECK(sim.el.position[l] == l0);
}

TEST_CASE("mechanical: relaxation makes no equilibrium check at step 0", "[mechanical]") {
  // Guards against: the initial evaluation (step 0, before any relaxation) taken as a check:
  // its load would become the reference, and the first real check could pass on it. Checks
  // every step, the same balanced load throughout: the first record is at step 2 (step 1
  // compares with no earlier check).
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(rod(6, kRodA), c);
  TestSpec spec = rod_spec(TestKind::tensile, LoadingMethod::relaxation);
  spec.increments = 3;
  MechanicalTestStage t(sim, spec, kRodR);
  for (std::int64_t s = 0; s <= 2; ++s) {
    sim.step = s;
    set_grip_forces(sim, t, 2.0, -2.0);
    t.after_forces(sim);
    CHECK(t.records().size() == (s < 2 ? 0u : 1u));
  }
  REQUIRE_FALSE(t.records().empty());
  CHECK(t.records()[0].step == 2);
}

// The grips' stored velocities are the time derivative of their imposed motion (loading at
// a strain rate), so velocity fields and the kinetic energy show them moving: tensile grips
// at ±rate sep0 / 2 along x (their x is held, and the integrator's kick zeroes held
// components, so the velocity is set after it), bending and torsion grips turning at
// ±grip_angle(rate) about z or x through their centroids. Checked against the grips' own
// motion: over one step each grip element moves by dt × its velocity, to O(ω dt) for the
// turning ones.
TEST_CASE("mechanical: loading grips carry the velocity of their imposed motion", "[mechanical]") {
  for (const TestKind kind : {TestKind::tensile, TestKind::bending, TestKind::torsion}) {
    RunConfig c = test::basic_config();
    TestSpec spec = rod_spec(kind, LoadingMethod::loading);
    c.test = spec;
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    auto* t = static_cast<MechanicalTestStage*>(
        sim.add_stage(std::make_unique<MechanicalTestStage>(sim, spec, kRodR)));
    const double sep0 = t->separation0();
    const double turn = 0.5 * spec.strain_rate * sep0 / kRodR;  // rad/s, right grip
    const Vec3 axis = kind == TestKind::bending ? Vec3::UnitZ() : Vec3::UnitX();
    // From the start (the loading's initial velocity field).
    for (int g = 0; g < 2; ++g)
      for (const Index idx : g == 0 ? t->left() : t->right()) {
        const auto i = static_cast<std::size_t>(idx);
        const double sign = g == 0 ? -1.0 : 1.0;
        if (kind == TestKind::tensile)
          CHECK(sim.el.velocity[i].x() == Approx(sign * 0.5 * spec.strain_rate * sep0));
        else
          CHECK((sim.el.angular_velocity[i] - sign * turn * axis).norm() < 1e-12 * turn);
      }
    sim.compute_forces();
    for (int n = 0; n < 4; ++n) {
      const std::vector<Vec3> before = sim.el.position;
      sim.advance();
      INFO("test " << static_cast<int>(kind) << ", step " << sim.step);
      for (int g = 0; g < 2; ++g) {
        const double sign = g == 0 ? -1.0 : 1.0;
        for (const Index idx : g == 0 ? t->left() : t->right()) {
          const auto i = static_cast<std::size_t>(idx);
          const Vec3 v = sim.el.velocity[i];
          const Vec3 moved = (sim.el.position[i] - before[i]) / sim.dt;
          if (kind == TestKind::tensile) {
            CHECK(v.x() == Approx(sign * 0.5 * spec.strain_rate * sep0).epsilon(1e-12));
            CHECK(moved.x() == Approx(v.x()).epsilon(1e-9));
          } else {
            CHECK((sim.el.angular_velocity[i] - sign * turn * axis).norm() < 1e-12 * turn);
            CHECK((moved - v).norm() < 1e-6 * turn * kRodR);
          }
        }
      }
    }
    // The kinetic energy counts them: at least the grips' ½ m v².
    double grips = 0.0;
    for (const Index idx : t->right()) {
      const auto i = static_cast<std::size_t>(idx);
      grips += 0.5 * sim.el.mass[i] * sim.el.velocity[i].squaredNorm();
    }
    CHECK(grips > 0.0);
    CHECK(sim.kinetic_energy() >= grips);
  }
}

// A boundary group released during a test rebuilds the boundary masks from the groups; the
// test's grips keep theirs (x held in tension, everything in bending), so they stay where
// the loading puts them.
TEST_CASE("mechanical: releasing a boundary group keeps the grips' constraints",
          "[mechanical][boundary]") {
  for (const TestKind kind : {TestKind::tensile, TestKind::bending}) {
    RunConfig c = test::basic_config();
    TestSpec spec = rod_spec(kind, LoadingMethod::loading);
    c.test = spec;
    GroupSpec side = test::face_group("side", 1, -1, 0.6 * kRodA, {false, true, false});
    Simulation sim = test::make_sim(rod(6, kRodA), c);
    side.release_time = 1.5 * sim.dt;
    c.groups = {side};
    sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
    auto* t = static_cast<MechanicalTestStage*>(
        sim.add_stage(std::make_unique<MechanicalTestStage>(sim, spec, kRodR)));
    const std::uint8_t grip_mask = kind == TestKind::tensile ? 0x01 : Simulation::kFixAll;
    sim.compute_forces();
    for (int n = 0; n < 4; ++n) sim.advance();  // released at step 2
    INFO("test " << static_cast<int>(kind));
    for (const auto* grip : {&t->left(), &t->right()})
      for (const Index idx : *grip) {
        const auto i = static_cast<std::size_t>(idx);
        CHECK((sim.fixed[i] & grip_mask) == grip_mask);
      }
    // The released group holds nothing any more (its members off the grips are free).
    CHECK(sim.fixed[rod_index(2, 0, 1)] == 0);
    // Tension: the grips at ±rate t sep0 / 2 from where they started.
    if (kind == TestKind::tensile)
      for (const Index idx : t->right()) {
        const auto i = static_cast<std::size_t>(idx);
        CHECK(sim.el.position[i].x() - sim.position0[i].x() ==
              Approx(0.5 * spec.strain_rate * sim.time * t->separation0()).epsilon(1e-9));
      }
  }
}

// Failure criteria (paper section 4, DESIGN.md 3.4): closed-form element stresses, exact
// threshold, order and thread-count independence, Rankine beam stresses and modes, a small
// lattice pulled to failure, and the runner's event files.
#include <omp.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

#include "core/measure/observers.hpp"
#include "core/model/failure.hpp"
#include "core/model/hydrostatic_criterion.hpp"
#include "core/model/rankine_criterion.hpp"
#include "core/scene/boundary.hpp"
#include "core/scene/indenter.hpp"
#include "core/scene/scene.hpp"
#include "io/csv.hpp"
#include "io/runner.hpp"
#include "support.hpp"

using namespace granosim;
using granosim::test::basic_config;
using granosim::test::make_sim;

namespace {

constexpr double kPi = std::numbers::pi;

RunConfig hydro_config(double threshold, StressVolume volume = StressVolume::fraction) {
  RunConfig c = basic_config();
  c.failure.criterion = CriterionKind::hydrostatic;
  c.failure.hydrostatic_threshold = threshold;
  c.failure.volume = volume;
  return c;
}

RunConfig rankine_config(double threshold) {
  RunConfig c = basic_config();
  c.failure.criterion = CriterionKind::rankine;
  c.failure.rankine_threshold = threshold;
  return c;
}

// Two elements of radius a/2 joined along x; sample volume fraction phi.
Sample pair_sample(double a, double phi) {
  Sample s = test::list_sample({Vec3::Zero(), Vec3(a, 0, 0)}, {0.5 * a, 0.5 * a}, {{0, 1}});
  s.report.volume_fraction = phi;
  return s;
}

// Simulation with the configured boundary groups and failure stage, in setup_scene's order
// (the runner test below goes through setup_scene itself).
Simulation failure_sim(const Sample& s, const RunConfig& c) {
  Simulation sim = make_sim(s, c);
  if (!c.groups.empty()) sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
  if (auto f = make_failure_stage(sim)) sim.add_stage(std::move(f));
  return sim;
}

// pair_sample(a, 0.6) under c with element 1 pulled to a (1 + eps) along x and turned by
// `twist` about x, the elements' ids set to `ids` if given, and the loads of that state
// evaluated (the failure stage has run on it).
Simulation loaded_pair(const RunConfig& c, double a, double eps, double twist = 0.0,
                       std::vector<std::int64_t> ids = {}) {
  Simulation sim = failure_sim(pair_sample(a, 0.6), c);
  if (!ids.empty()) sim.el.id = std::move(ids);
  sim.el.position[1].x() = a * (1.0 + eps);
  if (twist != 0.0) sim.el.orientation[1] = Quat(Eigen::AngleAxisd(twist, Vec3::UnitX()));
  sim.compute_forces();
  return sim;
}

// A simple cubic lattice with its true volume fraction π/6 (the `fraction` volume is a³).
Sample sc_sample(int n, double a) {
  Sample s = test::cubic_sample(n, a);
  s.report.volume_fraction = kPi / 6.0;
  return s;
}

std::set<std::int64_t> critical_ids(const Simulation& sim) {
  std::set<std::int64_t> ids;
  for (std::size_t i = 0; i < sim.el.size(); ++i)
    if (sim.critical_step[i] >= 0) ids.insert(sim.el.id[i]);
  return ids;
}

// Clamp at −x, grip at +x pulled along x (both with all rotations fixed).
std::vector<GroupSpec> pull_groups(double thickness, double velocity) {
  GroupSpec hold;
  hold.name = "clamp";
  hold.region.kind = RegionKind::face;
  hold.region.face_axis = 0;
  hold.region.face_side = -1;
  hold.region.thickness = thickness;
  hold.fix_translation = {true, true, true};
  hold.fix_rotation = {true, true, true};
  GroupSpec pull = hold;
  pull.name = "grip";
  pull.region.face_side = 1;
  pull.fix_translation = {false, false, false};
  pull.has_velocity = true;
  pull.velocity = Vec3(velocity, 0, 0);
  return {hold, pull};
}

}  // namespace

// ---- (a) closed-form small cases --------------------------------------------------------

TEST_CASE("failure: one stretched beam gives tr(sigma)/3 = L EA eps / (6 Omega)", "[failure]") {
  const double a = 2e-6, eps = 1e-3, phi = 0.5;
  for (StressVolume vol : {StressVolume::fraction, StressVolume::sphere}) {
    RunConfig c = hydro_config(1e30, vol);  // never reached
    Simulation sim = failure_sim(pair_sample(a, phi), c);
    REQUIRE(sim.find_stage<HydrostaticCriterion>() != nullptr);
    const double L = a * (1.0 + eps);
    sim.el.position[1].x() = L;
    sim.compute_forces();
    const double r = sim.beams.ref[0].radius;
    const double EA = c.beam.young_modulus * kPi * r * r;
    CHECK(sim.beams.load[0].force1.x() == Approx(EA * eps).epsilon(1e-9));
    const double sphere = 4.0 / 3.0 * kPi * std::pow(0.5 * a, 3);
    const double omega = vol == StressVolume::fraction ? sphere / phi : sphere;
    CHECK(element_volume(sim, 0, vol) == Approx(omega).epsilon(1e-14));
    const double expected = L * EA * eps / (6.0 * omega);
    for (Index i : {0, 1}) {
      CHECK(sim.mean_stress[static_cast<std::size_t>(i)] == Approx(expected).epsilon(1e-9));
      const Mat3 s = element_stress(sim, i);
      CHECK(s(0, 0) == Approx(L * EA * eps / (2.0 * omega)).epsilon(1e-9));
      CHECK(s.trace() / 3.0 == Approx(sim.mean_stress[static_cast<std::size_t>(i)]).epsilon(1e-14));
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q)
          if (p + q > 0) CHECK(std::abs(s(p, q)) <= 1e-12 * s(0, 0));
    }
    CHECK(mean_stresses(sim) == sim.mean_stress);  // observer path: bit-identical
  }
}

TEST_CASE("failure: compression is negative and a chain's middle element sums both beams",
          "[failure]") {
  const double a = 2e-6, eps = -2e-4;
  Sample s = test::list_sample({Vec3::Zero(), Vec3(a, 0, 0), Vec3(2 * a, 0, 0)},
                               {0.5 * a, 0.5 * a, 0.5 * a}, {{0, 1}, {1, 2}});
  RunConfig c = hydro_config(1e30, StressVolume::sphere);
  Simulation sim = failure_sim(s, c);
  for (int i = 0; i < 3; ++i) sim.el.position[static_cast<std::size_t>(i)].x() *= 1.0 + eps;
  sim.compute_forces();
  const double r = sim.beams.ref[0].radius;
  const double EA = c.beam.young_modulus * kPi * r * r;
  const double omega = 4.0 / 3.0 * kPi * std::pow(0.5 * a, 3);
  const double one = a * (1 + eps) * EA * eps / (6.0 * omega);
  CHECK(one < 0.0);
  CHECK(sim.mean_stress[0] == Approx(one).epsilon(1e-9));
  CHECK(sim.mean_stress[1] == Approx(2.0 * one).epsilon(1e-9));
  CHECK(sim.mean_stress[2] == Approx(one).epsilon(1e-9));
}

TEST_CASE("failure: a chain's middle element breaks both its beams, recorded at its stress",
          "[failure]") {
  // Stretched 3-element chain: the middle element's mean stress is twice the ends'. With the
  // threshold between the two, only the middle one is critical; each of its beams is
  // recorded with the larger mean stress of its two ends, the middle's.
  const double a = 2e-6, eps = 1e-3;
  Sample s = test::list_sample({Vec3::Zero(), Vec3(a, 0, 0), Vec3(2 * a, 0, 0)},
                               {0.5 * a, 0.5 * a, 0.5 * a}, {{0, 1}, {1, 2}});
  auto stretched = [&](double threshold) {
    Simulation sim = failure_sim(s, hydro_config(threshold, StressVolume::sphere));
    for (auto& x : sim.el.position) x.x() *= 1.0 + eps;
    return sim;
  };
  Simulation probe = stretched(1e30);
  probe.compute_forces();
  const double end = probe.mean_stress[0], middle = probe.mean_stress[1];
  REQUIRE(middle == Approx(2.0 * end).epsilon(1e-9));
  Simulation sim = stretched(1.5 * end);
  sim.compute_forces();
  CHECK(sim.critical_step == std::vector<std::int64_t>{-1, 0, -1});
  CHECK(sim.beams.intact == std::vector<std::uint8_t>{0, 0});
  const auto& log = sim.find_stage<FailureStage>()->log();
  REQUIRE(log.critical.size() == 1);
  CHECK(log.critical[0].element_id == 1);
  CHECK(log.critical[0].mean_stress == middle);
  REQUIRE(log.broken.size() == 2);
  for (const BrokenBeamEvent& e : log.broken) CHECK(e.stress == middle);
  CHECK(log.broken[0].beam == 0);
  CHECK(log.broken[1].beam == 1);
}

TEST_CASE("failure: the elastic energy counts intact beams only", "[failure][output]") {
  // Stretched 3-element chain: each beam stores ½ (EA/L0) (L − L0)². Breaking one (its
  // strain is still there) removes its share from the elastic_energy curve.
  const double a = 2e-6, eps = 1e-3;
  Sample s = test::list_sample({Vec3::Zero(), Vec3(a, 0, 0), Vec3(2 * a, 0, 0)},
                               {0.5 * a, 0.5 * a, 0.5 * a}, {{0, 1}, {1, 2}});
  Simulation sim = make_sim(s, basic_config());
  for (auto& x : sim.el.position) x.x() *= 1.0 + eps;
  const double one = 0.5 * axial_stiffness(sim.beams.ref[0], sim.beam_material) * a * eps * a * eps;
  CHECK(elastic_energy(sim) == Approx(2.0 * one).epsilon(1e-9));
  sim.beams.intact[1] = 0;
  CHECK(elastic_energy(sim) == Approx(one).epsilon(1e-9));
  sim.beams.intact[0] = 0;
  CHECK(elastic_energy(sim) == 0.0);
}

// ---- (b) uniform extension of a simple cubic lattice -------------------------------------

TEST_CASE("failure: sc lattice under uniaxial strain has sigma_xx = EA eps / a^2 inside",
          "[failure]") {
  const int n = 5;
  const double a = 1e-6, eps = 1e-4;
  RunConfig c = hydro_config(1e30);
  Simulation sim = failure_sim(sc_sample(n, a), c);
  // Affine uniaxial strain along x: no relaxation needed for sc (x beams stretch, y and z
  // beams keep their length and direction, no rotations).
  for (auto& x : sim.el.position) x.x() *= 1.0 + eps;
  sim.compute_forces();
  const double r = sim.beams.ref[0].radius;
  const double EA = c.beam.young_modulus * kPi * r * r;
  const Index centre = (2 * n + 2) * n + 2;
  // φ = π/6: Ω = (4/3)π(a/2)³/φ = a³, the lattice cell.
  CHECK(element_volume(sim, centre, StressVolume::fraction) == Approx(a * a * a).epsilon(1e-14));
  const Mat3 s = element_stress(sim, centre);
  // Two x beams of force EAε and arm a(1+ε) over 2Ω = 2a³: EAε(1+ε)/a² (the (1+ε) because
  // eq. 2 uses the current arm and the reference cell volume).
  const double sxx = EA * eps * (1.0 + eps) / (a * a);
  INFO("applied stress EA eps / a^2 = " << EA * eps / (a * a) << " Pa");
  CHECK(s(0, 0) == Approx(sxx).epsilon(1e-9));
  CHECK(s(0, 0) == Approx(EA * eps / (a * a)).epsilon(2 * eps));
  for (int p = 0; p < 3; ++p)
    for (int q = 0; q < 3; ++q)
      if (p + q > 0) CHECK(std::abs(s(p, q)) <= 1e-12 * sxx);
  CHECK(sim.mean_stress[static_cast<std::size_t>(centre)] == Approx(sxx / 3.0).epsilon(1e-9));
  // Surface elements normal to x carry one x beam: half the stress.
  const Index face = (0 * n + 2) * n + 2;
  CHECK(sim.mean_stress[static_cast<std::size_t>(face)] == Approx(sxx / 6.0).epsilon(1e-9));
  // tr(σ)/3 from the full tensor agrees with the stage everywhere.
  for (std::size_t i = 0; i < sim.el.size(); ++i)
    CHECK(element_stress(sim, static_cast<Index>(i)).trace() / 3.0 ==
          Approx(sim.mean_stress[i]).margin(1e-12 * sxx));
}

TEST_CASE("failure: a held face's reaction completes the stress of its elements (contact loads)",
          "[failure]") {
  // The sc lattice of the test above, its two x faces held in x (face groups). A face element
  // has one x beam; the support's reaction on it, applied where it meets the face (r n from
  // its centre), stands for the missing beam, so with failure.contact_loads its mean stress
  // is the interior's. Without, it is half (the beams only, eq. 2 literally).
  const int n = 5;
  const double a = 1e-6, eps = 1e-4;
  // 0.6 a: the centre layer (the bounds are the spheres').
  const GroupSpec lo = test::face_group("lo", 0, -1, 0.6 * a, {true, false, false});
  const GroupSpec hi = test::face_group("hi", 0, 1, 0.6 * a, {true, false, false});
  const Index centre = (2 * n + 2) * n + 2;
  const Index face_lo = (0 * n + 2) * n + 2, face_hi = (4 * n + 2) * n + 2;
  for (bool contact : {true, false}) {
    RunConfig c = hydro_config(1e30);
    c.failure.contact_loads = contact;
    c.groups = {lo, hi};
    Simulation sim = failure_sim(sc_sample(n, a), c);
    for (auto& x : sim.el.position) x.x() *= 1.0 + eps;
    sim.compute_forces();
    const double r = sim.beams.ref[0].radius;
    const double EA = c.beam.young_modulus * kPi * r * r;
    const double cell = a * a * a;  // Ω (volume fraction π/6)
    const double interior = 2.0 * a * (1.0 + eps) * EA * eps / (6.0 * cell);
    CHECK(sim.mean_stress[static_cast<std::size_t>(centre)] == Approx(interior).epsilon(1e-9));
    // One x beam, a(1+ε) EAε, plus (contact) the reaction EAε at the arm a/2: 2 · a/2 · EAε.
    const double face = (a * (1.0 + eps) + (contact ? a : 0.0)) * EA * eps / (6.0 * cell);
    INFO("contact loads " << contact);
    CHECK(sim.contact_loads.size() == (contact ? 2u * n * n : 0u));
    for (Index f : {face_lo, face_hi}) {
      const auto u = static_cast<std::size_t>(f);
      CHECK(sim.mean_stress[u] == Approx(face).epsilon(1e-9));
      if (contact) CHECK(sim.mean_stress[u] == Approx(interior).epsilon(eps));
      // The full tensor holds the same terms, and the observer path gives the same bits.
      CHECK(element_stress(sim, f).trace() / 3.0 == Approx(sim.mean_stress[u]).epsilon(1e-12));
    }
    CHECK(mean_stresses(sim) == sim.mean_stress);
  }
}

TEST_CASE("failure: the indenter's contact force enters the stress of the element it presses",
          "[failure][indenter]") {
  // An sc block with its bottom face held in y, the indenter pressed into the top face. The
  // forces are the same with and without failure.contact_loads; the mean stress differs by
  // the contact's term, arm · f / Ω with the arm r_j from the centre towards the indenter
  // (−r_j f/|f|): −2 r_j |f| / (6 Ω) for a pressed element, 0 for every other one.
  const int n = 5;
  const double a = 1e-6;
  std::vector<double> stress[2];
  std::vector<Vec3> force[2];
  std::vector<Simulation::ContactLoad> loads;
  for (int contact = 0; contact < 2; ++contact) {
    RunConfig c = hydro_config(1e30);
    c.failure.contact_loads = contact == 1;
    c.indenter.enabled = true;
    c.indenter.radius = 3e-6;
    c.indenter.velocity = 1.0;
    c.groups = {test::face_group("bottom", 1, -1, 0.6 * a, {false, true, false})};
    Simulation sim = make_sim(sc_sample(n, a), c);
    sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
    sim.add_stage(std::make_unique<IndenterStage>(sim, c.indenter));
    sim.add_stage(make_failure_stage(sim));
    sim.time = 2e-8 / c.indenter.velocity;  // 20 nm of travel
    for (auto& st : sim.stages) st->prescribe(sim);
    sim.compute_forces();
    stress[contact] = sim.mean_stress;
    force[contact] = sim.el.force;
    if (contact == 1) loads = sim.contact_loads;
  }
  CHECK(force[0] == force[1]);
  // The beams are unloaded (the lattice is undeformed): only the indenter's contacts load
  // elements, and the bottom face's elements carry no force, hence no reaction.
  REQUIRE(loads.size() >= 1);
  std::vector<double> expected(stress[0].size(), 0.0);
  const double cell = a * a * a;
  for (const auto& l : loads) {
    const auto u = static_cast<std::size_t>(l.element);
    REQUIRE(l.force.norm() > 0.0);
    CHECK(l.force.y() < 0.0);  // pushed down
    CHECK(l.arm.norm() == Approx(0.5 * a).epsilon(1e-12));
    CHECK(l.arm.dot(l.force) == Approx(-0.5 * a * l.force.norm()).epsilon(1e-12));
    expected[u] += -2.0 * 0.5 * a * l.force.norm() / (6.0 * cell);
  }
  for (std::size_t u = 0; u < expected.size(); ++u) {
    INFO("element " << u);
    if (expected[u] == 0.0) {
      CHECK(stress[1][u] == stress[0][u]);
    } else {
      CHECK(stress[1][u] - stress[0][u] == Approx(expected[u]).epsilon(1e-9));
      CHECK(stress[1][u] < stress[0][u]);  // compression
    }
  }
}

// ---- (c) breaking exactly at the threshold -----------------------------------------------

TEST_CASE("failure: the threshold itself breaks, the next double above does not", "[failure]") {
  const double a = 2e-6, eps = 1e-3;
  auto stretched = [&](double threshold) { return loaded_pair(hydro_config(threshold), a, eps); };
  const Simulation probe = stretched(1e30);
  const double ms = probe.mean_stress[0];
  REQUIRE(ms > 0.0);
  REQUIRE(probe.mean_stress[1] == ms);

  Simulation at = stretched(ms);
  CHECK(at.critical_step == std::vector<std::int64_t>{0, 0});
  CHECK(at.beams.intact[0] == 0);
  CHECK(at.broken_step[0] == 0);
  const auto& log = at.find_stage<FailureStage>()->log();
  REQUIRE(log.critical.size() == 2);
  CHECK(log.critical[0].element_id == 0);
  CHECK(log.critical[1].element_id == 1);
  CHECK(log.critical[0].mean_stress == ms);
  REQUIRE(log.broken.size() == 1);  // the shared beam is broken and recorded once
  CHECK(log.broken[0].beam == 0);
  CHECK(log.broken[0].mode == BreakMode::axial);  // the beam's load: axial only
  CHECK(log.broken[0].criterion == CriterionKind::hydrostatic);
  CHECK(log.broken[0].midpoint.x() == Approx(0.5 * a * (1 + eps)));
  CHECK(log.first_break_step() == 0);
  // Loop order: this step's forces still hold the broken beam; the next evaluation drops it.
  CHECK(at.el.force[0].x() > 0.0);
  at.compute_forces();
  CHECK(at.el.force[0].norm() == 0.0);
  CHECK(at.mean_stress[0] == 0.0);
  CHECK(log.critical.size() == 2);  // critical once

  const Simulation above = stretched(std::nextafter(ms, kInfinity));
  CHECK(above.critical_step == std::vector<std::int64_t>{-1, -1});
  CHECK(above.beams.intact[0] == 1);
  CHECK(above.find_stage<FailureStage>()->log().broken.empty());
  CHECK(std::isnan(above.find_stage<FailureStage>()->log().first_break_time()));
}

TEST_CASE("failure: a lattice threshold at the largest mean stress breaks exactly those elements",
          "[failure]") {
  const int n = 4;
  const double a = 1e-6;
  auto strained = [&](double threshold) {
    Simulation sim = failure_sim(sc_sample(n, a), hydro_config(threshold));
    for (std::size_t i = 0; i < sim.el.size(); ++i) {
      Vec3& x = sim.el.position[i];
      x = Vec3(x.x() * (1 + 3e-4) + 1e-3 * x.y(), x.y() * (1 + 1e-4), x.z() * (1 - 5e-5));
    }
    return sim;
  };
  Simulation probe = strained(1e30);
  probe.compute_forces();
  const double top = *std::max_element(probe.mean_stress.begin(), probe.mean_stress.end());
  Simulation sim = strained(top);
  sim.compute_forces();
  std::size_t expected = 0;
  for (std::size_t i = 0; i < sim.el.size(); ++i) {
    const bool hit = probe.mean_stress[i] == top;
    expected += hit;
    CHECK((sim.critical_step[i] == 0) == hit);
  }
  CHECK(expected >= 1);
  CHECK(sim.find_stage<FailureStage>()->log().critical.size() == expected);
}

// ---- (c') groups with breakable: false -------------------------------------------------

// A chain of four elements along x stretched uniformly: every element is above the
// threshold. Group "held" (elements 0 and 1, by a box) has breakable: false.
TEST_CASE(
    "failure: a group with breakable false is never critical but loses its beams to "
    "critical neighbours",
    "[failure]") {
  const double a = 2e-6, eps = 1e-3;
  Sample s = test::list_sample({Vec3::Zero(), Vec3(a, 0, 0), Vec3(2 * a, 0, 0), Vec3(3 * a, 0, 0)},
                               {0.5 * a, 0.5 * a, 0.5 * a, 0.5 * a}, {{0, 1}, {1, 2}, {2, 3}});
  s.report.volume_fraction = 0.6;
  GroupSpec held;
  held.name = "held";
  held.region.kind = RegionKind::box;
  held.region.min = Vec3(-a, -a, -a);
  held.region.max = Vec3(1.5 * a, a, a);  // elements 0 and 1
  auto stretched = [&](const RunConfig& c) {
    Simulation sim = failure_sim(s, c);
    for (auto& x : sim.el.position) x.x() *= 1.0 + eps;
    return sim;
  };
  for (const bool breakable : {true, false}) {
    held.breakable = breakable;
    INFO("breakable " << breakable);
    {                                   // hydrostatic
      RunConfig c = hydro_config(1.0);  // far below every element's mean stress
      c.groups = {held};
      Simulation sim = stretched(c);
      CHECK(sim.unbreakable == std::vector<std::uint8_t>{!breakable, !breakable, 0, 0});
      sim.compute_forces();
      for (double m : sim.mean_stress) CHECK(m > 1.0);  // all above the threshold
      if (breakable) {
        CHECK(sim.critical_step == std::vector<std::int64_t>{0, 0, 0, 0});
        CHECK(sim.beams.intact == std::vector<std::uint8_t>{0, 0, 0});
      } else {
        // 0 and 1 are held; 2 and 3 are critical and break beams 1-2 and 2-3; beam 0-1
        // (both ends held) stays.
        CHECK(sim.critical_step == std::vector<std::int64_t>{-1, -1, 0, 0});
        CHECK(sim.beams.intact == std::vector<std::uint8_t>{1, 0, 0});
        CHECK(sim.find_stage<FailureStage>()->log().critical.size() == 2);
      }
    }
    {  // rankine
      RunConfig c = rankine_config(1.0);
      c.groups = {held};
      Simulation sim = stretched(c);
      sim.compute_forces();
      // Beam 0-1 has both ends held; beam 1-2 only one: it breaks.
      if (breakable)
        CHECK(sim.beams.intact == std::vector<std::uint8_t>{0, 0, 0});
      else
        CHECK(sim.beams.intact == std::vector<std::uint8_t>{1, 0, 0});
    }
  }
}

// ---- (d) order independence --------------------------------------------------------------

TEST_CASE("failure: permuting elements and beams gives the same critical set", "[failure]") {
  // A jittered 4×4×4 arrangement with random radii, bonded within 1.5 spacings.
  const double a = 1e-6;
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> pos;
  std::vector<double> rad;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) {
        pos.push_back(a * Vec3(i + 0.15 * u(rng), j + 0.15 * u(rng), k + 0.15 * u(rng)));
        rad.push_back(0.5 * a * (1.0 + 0.1 * u(rng)));
      }
  const auto n = pos.size();
  std::vector<std::array<Index, 2>> bonds;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if ((pos[i] - pos[j]).norm() < 1.5 * a)
        bonds.push_back({static_cast<Index>(i), static_cast<Index>(j)});
  // Deformation by element id: a general affine strain, a random displacement, a rotation.
  std::vector<Vec3> jitter(n), spin(n);
  for (std::size_t i = 0; i < n; ++i) {
    jitter[i] = 2e-4 * a * Vec3(u(rng), u(rng), u(rng));
    spin[i] = 1e-3 * Vec3(u(rng), u(rng), u(rng));
  }
  Mat3 F;
  F << 1 + 4e-4, 1e-4, 0, -2e-4, 1 + 1e-4, 3e-4, 0, 1e-4, 1 - 1e-4;
  auto deform = [&](Simulation& sim) {
    for (std::size_t i = 0; i < sim.el.size(); ++i) {
      const auto id = static_cast<std::size_t>(sim.el.id[i]);
      sim.el.position[i] = F * sim.el.position[i] + jitter[id];
      sim.el.orientation[i] = Quat(Eigen::AngleAxisd(spin[id].norm(), spin[id].normalized()));
    }
  };
  RunConfig c = hydro_config(1e30);
  auto build = [&](const std::vector<std::size_t>& perm, const std::vector<std::size_t>& border,
                   bool swap_ends, double threshold) {
    std::vector<std::size_t> where(n);  // old index -> new index
    for (std::size_t k = 0; k < n; ++k) where[perm[k]] = k;
    std::vector<Vec3> p(n);
    std::vector<double> r(n);
    for (std::size_t k = 0; k < n; ++k) {
      p[k] = pos[perm[k]];
      r[k] = rad[perm[k]];
    }
    std::vector<std::array<Index, 2>> b;
    for (std::size_t k = 0; k < bonds.size(); ++k) {
      const auto& bo = bonds[border[k]];
      Index i = static_cast<Index>(where[static_cast<std::size_t>(bo[0])]);
      Index j = static_cast<Index>(where[static_cast<std::size_t>(bo[1])]);
      if (swap_ends && (k % 2 == 1)) std::swap(i, j);
      b.push_back({i, j});
    }
    Sample s = test::list_sample(p, r, b);
    s.report.volume_fraction = 0.6;
    RunConfig cc = c;
    cc.failure.hydrostatic_threshold = threshold;
    State st = assemble(s, cc.material, cc.beam);
    for (std::size_t k = 0; k < n; ++k) st.elements.id[k] = static_cast<std::int64_t>(perm[k]);
    Simulation sim(std::move(st.elements), std::move(st.beams), cc);
    if (auto f = make_failure_stage(sim)) sim.add_stage(std::move(f));
    deform(sim);
    sim.compute_forces();
    return sim;
  };
  std::vector<std::size_t> ident(n), bident(bonds.size());
  std::iota(ident.begin(), ident.end(), 0);
  std::iota(bident.begin(), bident.end(), 0);
  Simulation probe = build(ident, bident, false, 1e30);
  // Threshold halfway between the two middle mean stresses: no element sits within round-off.
  std::vector<double> sorted = probe.mean_stress;
  std::sort(sorted.begin(), sorted.end());
  const double thr = 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  REQUIRE(thr > 0.0);
  REQUIRE(sorted[n / 2] - sorted[n / 2 - 1] > 1e-6 * std::abs(sorted.back()));

  Simulation ref = build(ident, bident, false, thr);
  const auto ref_set = critical_ids(ref);
  CHECK(ref_set.size() == n - n / 2);
  std::vector<std::size_t> perm = ident, border = bident;
  std::shuffle(perm.begin(), perm.end(), rng);
  std::shuffle(border.begin(), border.end(), rng);
  Simulation other = build(perm, border, true, thr);
  CHECK(critical_ids(other) == ref_set);
  // Same stresses by id, to round-off (the sums run in another order).
  double worst = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    worst = std::max(worst, std::abs(other.mean_stress[k] - probe.mean_stress[perm[k]]));
  CHECK(worst <= 1e-9 * std::abs(sorted.back()));
  // Every beam of a critical element is broken, in both orders.
  for (const Simulation* s : {&ref, &other})
    for (std::size_t b = 0; b < s->beams.size(); ++b) {
      const bool crit = s->critical_step[static_cast<std::size_t>(s->beams.first[b])] >= 0 ||
                        s->critical_step[static_cast<std::size_t>(s->beams.second[b])] >= 0;
      CHECK(static_cast<bool>(s->beams.intact[b]) == !crit);
    }
}

// ---- (e) Rankine --------------------------------------------------------------------------

TEST_CASE("failure: Rankine stress of combined loads against hand values", "[failure]") {
  // r = 1: A = π, I = π/4, J = π/2.
  auto loads = [](double N, Vec3 M1, Vec3 M2, double Mt) {
    return BeamInternalLoads{N, M1, M2, Mt};
  };
  // N/A = 2, r|M1|/I = 3 (the larger end), r|Mt|/J = 4.
  const Vec3 m3 = 0.75 * kPi * Vec3(0, 0.6, 0.8);
  RankineStress s = rankine_stress(loads(2 * kPi, m3, Vec3(0, kPi / 4, 0), -2 * kPi), 1.0);
  CHECK(s.normal == Approx(5.0));
  CHECK(s.shear == Approx(4.0));
  CHECK(s.equivalent == Approx(0.5 * (5.0 + std::sqrt(89.0))));
  CHECK(s.mode == BreakMode::torsion);
  s = rankine_stress(loads(2 * kPi, Vec3(0, kPi / 4, 0), m3, -kPi), 1.0);  // M2 larger now
  CHECK(s.equivalent == Approx(0.5 * (5.0 + std::sqrt(41.0))));
  CHECK(s.mode == BreakMode::bending);
  s = rankine_stress(loads(4 * kPi, m3, Vec3::Zero(), kPi), 1.0);
  CHECK(s.equivalent == Approx(0.5 * (7.0 + std::sqrt(65.0))));
  CHECK(s.mode == BreakMode::axial);
  s = rankine_stress(loads(-4 * kPi, Vec3::Zero(), Vec3::Zero(), 0.0), 1.0);  // compression
  CHECK(s.equivalent == Approx(0.0).margin(1e-15));
  CHECK(s.mode == BreakMode::axial);
  s = rankine_stress(loads(0.0, Vec3::Zero(), Vec3::Zero(), kPi / 2), 1.0);  // pure torsion
  CHECK(s.equivalent == Approx(1.0));
  // Scaling with the radius: σ ∝ N/r², M/r³.
  s = rankine_stress(loads(8 * kPi, Vec3::Zero(), Vec3::Zero(), 0.0), 2.0);
  CHECK(s.equivalent == Approx(2.0));
}

TEST_CASE("failure: Rankine stage on a beam under tension + bending + torsion", "[failure]") {
  const double a = 2e-6;
  RunConfig c = rankine_config(1e30);
  const double E = c.beam.young_modulus;
  const double G = E / (2.0 * (1.0 + c.beam.poisson_ratio));
  struct Case {
    double eps, theta, psi;
    BreakMode mode;
  };
  // Beam radius r = a/4 = L0/4, so the bending stress 4EIθ/L0 · r/I is Eθ and the torsion
  // stress GJψ/L0 · r/J is Gψ/4.
  for (const Case& k :
       {Case{0.5e-4, 1e-4, 4e-4, BreakMode::bending}, Case{2e-4, 1e-4, 4e-4, BreakMode::axial},
        Case{0.5e-4, 1e-4, 2e-3, BreakMode::torsion}}) {
    Simulation sim = failure_sim(pair_sample(a, 1.0), c);
    auto* stage = sim.find_stage<RankineCriterion>();
    REQUIRE(stage != nullptr);
    // Element 2: stretched by ε, rotated by ψ about the beam axis x, then by θ about z.
    sim.el.position[1].x() = a * (1.0 + k.eps);
    sim.el.orientation[1] = Quat(Eigen::AngleAxisd(k.theta, Vec3::UnitZ())) *
                            Quat(Eigen::AngleAxisd(k.psi, Vec3::UnitX()));
    sim.compute_forces();
    const double sigma = E * k.eps + E * k.theta;
    const double tau = G * k.psi / 4.0;
    const double hand = 0.5 * (sigma + std::sqrt(sigma * sigma + 4.0 * tau * tau));
    CHECK(stage->equivalent_stress()[0] == Approx(hand).epsilon(1e-6));
    // Against the beam law's own internal loads (recovery from the stored end loads).
    const BeamLoads L = beam_loads({sim.el.position[0], sim.el.orientation[0].toRotationMatrix()},
                                   {sim.el.position[1], sim.el.orientation[1].toRotationMatrix()},
                                   sim.beams.ref[0], sim.beam_material);
    const RankineStress direct =
        rankine_stress({L.axial, L.moment1, L.moment2, L.twist_moment}, sim.beams.ref[0].radius);
    CHECK(stage->equivalent_stress()[0] == Approx(direct.equivalent).epsilon(1e-12));
    CHECK(direct.mode == k.mode);

    // Threshold just below: breaks now, with the mode recorded.
    RunConfig c2 = c;
    c2.failure.rankine_threshold = direct.equivalent * (1.0 - 1e-9);
    Simulation brk = failure_sim(pair_sample(a, 1.0), c2);
    brk.el.position[1] = sim.el.position[1];
    brk.el.orientation[1] = sim.el.orientation[1];
    brk.compute_forces();
    const auto& log = brk.find_stage<FailureStage>()->log();
    REQUIRE(log.broken.size() == 1);
    CHECK(log.broken[0].mode == k.mode);
    CHECK(log.broken[0].criterion == CriterionKind::rankine);
    CHECK(log.broken[0].stress == Approx(direct.equivalent).epsilon(1e-12));
    CHECK(brk.beams.intact[0] == 0);
    CHECK(brk.broken_step[0] == 0);
    CHECK(log.critical.empty());
    CHECK(brk.critical_step == std::vector<std::int64_t>{-1, -1});
  }
}

// Each field of an event lands in the column its header names, and the criterion and mode
// codes are the documented ones (failure.hpp): fields with distinct values, so that two
// swapped columns cannot pass.
TEST_CASE("failure: event rows put each field under its own header", "[failure][output]") {
  const BrokenBeamEvent b{11,
                          2.5e-9,
                          17,
                          101,
                          202,
                          Vec3(1e-6, 2e-6, 3e-6),
                          CriterionKind::rankine,
                          BreakMode::torsion,
                          6.5e7};
  const auto bcols = broken_beam_columns();
  const auto brow = broken_beam_row(b);
  REQUIRE(brow.size() == bcols.size());
  const std::vector<std::pair<std::string, double>> bwant = {
      {"step", 11.0},      {"time_s", 2.5e-9}, {"beam", 17.0},      {"element1", 101.0},
      {"element2", 202.0}, {"x_m", 1e-6},      {"y_m", 2e-6},       {"z_m", 3e-6},
      {"criterion", 2.0},  {"mode", 3.0},      {"stress_Pa", 6.5e7}};
  for (const auto& [name, value] : bwant) {
    INFO(name);
    const auto at = std::find(bcols.begin(), bcols.end(), name);
    REQUIRE(at != bcols.end());
    CHECK(brow[static_cast<std::size_t>(at - bcols.begin())] == value);
  }
  FailureLog log;
  log.broken = {b};
  CHECK(broken_beam_rows(log) == std::vector<std::vector<double>>{brow});
  BrokenBeamEvent h = b;
  h.criterion = CriterionKind::hydrostatic;
  h.mode = BreakMode::bending;
  CHECK(broken_beam_row(h)[8] == 1.0);
  CHECK(broken_beam_row(h)[9] == 2.0);

  const CriticalElementEvent c{13, 3.5e-9, 303, 4, Vec3(4e-6, 5e-6, 6e-6), 4.1e7};
  const auto ccols = critical_element_columns();
  const auto crow = critical_element_row(c);
  REQUIRE(crow.size() == ccols.size());
  const std::vector<std::pair<std::string, double>> cwant = {
      {"step", 13.0}, {"time_s", 3.5e-9}, {"element", 303.0},       {"x_m", 4e-6},
      {"y_m", 5e-6},  {"z_m", 6e-6},      {"mean_stress_Pa", 4.1e7}};
  for (const auto& [name, value] : cwant) {
    INFO(name);
    const auto at = std::find(ccols.begin(), ccols.end(), name);
    REQUIRE(at != ccols.end());
    CHECK(crow[static_cast<std::size_t>(at - ccols.begin())] == value);
  }
  log.critical = {c};
  CHECK(critical_element_rows(log) == std::vector<std::vector<double>>{crow});
}

// ---- (f) thread-count determinism --------------------------------------------------------

TEST_CASE("failure: hydrostatic stage gives identical results for 1 and 2 threads",
          "[failure][determinism]") {
  RunConfig c = hydro_config(12e6);
  c.groups = pull_groups(0.6e-6, 10.0);
  c.groups[1].velocity = Vec3(10.0, 1.0, 0.5);
  c.integrator.damping = DampingKind::local;
  c.integrator.alpha = 0.2;
  struct Result {
    std::vector<double> ms;
    std::vector<std::int64_t> crit, broken;
    std::vector<Vec3> pos;
    std::size_t events;
  };
  std::vector<Result> results;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    Simulation sim = failure_sim(sc_sample(6, 1e-6), c);
    sim.el.angular_velocity[40] = Vec3(1e5, -2e5, 3e5);
    for (int k = 0; k < 150; ++k) sim.advance();
    results.push_back({sim.mean_stress, sim.critical_step, sim.broken_step, sim.el.position,
                       sim.find_stage<FailureStage>()->log().broken.size()});
  }
  omp_set_num_threads(omp_get_num_procs());
  CHECK(results[0].events > 0);
  CHECK(results[0].events < results[0].broken.size());  // breaking started, not finished
  CHECK(results[0].ms == results[1].ms);
  CHECK(results[0].crit == results[1].crit);
  CHECK(results[0].broken == results[1].broken);
  CHECK(results[0].events == results[1].events);
  bool same = results[0].pos.size() == results[1].pos.size();
  for (std::size_t i = 0; same && i < results[0].pos.size(); ++i)
    same = (results[0].pos[i].array() == results[1].pos[i].array()).all();
  CHECK(same);
}

// ---- (g) a lattice pulled to failure -----------------------------------------------------

TEST_CASE("failure: an sc bar pulled to failure records consistent events", "[failure]") {
  RunConfig c = hydro_config(12e6);
  c.groups = pull_groups(0.6e-6, 10.0);
  c.integrator.damping = DampingKind::local;
  c.integrator.alpha = 0.2;
  c.stop.max_steps = 1500;
  Simulation sim = failure_sim(sc_sample(6, 1e-6), c);
  const RunResult res = sim.run();  // the stability guard throws on NaN / runaway
  CHECK(res.steps == 1500);
  const auto& log = sim.find_stage<FailureStage>()->log();
  REQUIRE(!log.critical.empty());
  CHECK(static_cast<std::int64_t>(log.critical.size()) == critical_element_count(sim));
  CHECK(static_cast<std::int64_t>(log.broken.size()) == broken_beam_count(sim));
  // The bar is cut: some cross section has no intact x beam left.
  bool cut = false;
  for (int i = 0; i + 1 < 6 && !cut; ++i) {
    std::size_t intact = 0;
    for (std::size_t b = 0; b < sim.beams.size(); ++b) {
      const Vec3& p = sim.position0[static_cast<std::size_t>(sim.beams.first[b])];
      const Vec3& q = sim.position0[static_cast<std::size_t>(sim.beams.second[b])];
      if (std::abs(q.x() - p.x()) > 0.5e-6 && std::abs(std::min(p.x(), q.x()) - i * 1e-6) < 0.1e-6)
        intact += sim.beams.intact[b];
    }
    cut = intact == 0;
  }
  CHECK(cut);
  // Events agree with the arrays, are ordered (step, then index), finite.
  for (std::size_t k = 0; k < log.critical.size(); ++k) {
    const auto& e = log.critical[k];
    CHECK(sim.critical_step[static_cast<std::size_t>(e.element)] == e.step);
    CHECK(e.mean_stress >= c.failure.hydrostatic_threshold);
    CHECK(e.position.allFinite());
    if (k > 0) {
      const auto& p = log.critical[k - 1];
      CHECK((p.step < e.step || (p.step == e.step && p.element < e.element)));
    }
  }
  for (std::size_t k = 0; k < log.broken.size(); ++k) {
    const auto& e = log.broken[k];
    const auto b = static_cast<std::size_t>(e.beam);
    CHECK(sim.broken_step[b] == e.step);
    CHECK(sim.beams.intact[b] == 0);
    CHECK(e.midpoint.allFinite());
    if (k > 0) {
      const auto& p = log.broken[k - 1];
      CHECK((p.step < e.step || (p.step == e.step && p.beam < e.beam)));
    }
  }
  for (std::size_t b = 0; b < sim.beams.size(); ++b)
    CHECK((sim.broken_step[b] >= 0) == (sim.beams.intact[b] == 0));
  bool finite = true;
  for (double s : sim.mean_stress) finite = finite && std::isfinite(s);
  CHECK(finite);
  CHECK(log.first_break_step() == log.broken.front().step);
  CHECK(log.first_break_time() == Approx(static_cast<double>(log.first_break_step()) * sim.dt));
  // Tables for the runner.
  CHECK(critical_element_rows(log).size() == log.critical.size());
  const auto rows = broken_beam_rows(log);
  REQUIRE(rows.size() == log.broken.size());
  CHECK(rows[0].size() == broken_beam_columns().size());
  CHECK(rows[0][8] == 1.0);  // criterion hydrostatic
  // Mode: the dominant load of each beam broken with its critical elements; the bar's axial
  // beams (along the pull) carry tension.
  std::size_t axial = 0;
  for (std::size_t k = 0; k < log.broken.size(); ++k) {
    CHECK(rows[k][9] >= 1.0);
    CHECK(rows[k][9] <= 3.0);
    const std::size_t b = static_cast<std::size_t>(log.broken[k].beam);
    const Vec3 d = sim.position0[static_cast<std::size_t>(sim.beams.second[b])] -
                   sim.position0[static_cast<std::size_t>(sim.beams.first[b])];
    if (std::abs(d.x()) > 0.9 * d.norm()) {
      ++axial;
      CHECK(log.broken[k].mode == BreakMode::axial);
    }
  }
  CHECK(axial > 0);
}

namespace {

// The runner tests' scene: a 6 x 3 x 3 simple cubic lattice at a 12 MPa hydrostatic
// threshold, its two end faces pulled apart at 10 m/s under local damping, 1000 steps.
RunConfig pulled_lattice_config() {
  RunConfig c = hydro_config(12e6);
  c.sample.source = SampleSource::lattice;
  c.sample.shape.kind = ShapeKind::box;
  c.sample.shape.size = Vec3(6e-6, 3e-6, 3e-6);
  c.sample.lattice = LatticeKind::sc;
  c.sample.spacing = 1e-6;
  c.sample.bonding = BondingKind::cutoff;
  c.groups = pull_groups(0.6e-6, 10.0);
  c.integrator.damping = DampingKind::local;
  c.integrator.alpha = 0.2;
  c.stop.max_steps = 1000;
  return c;
}

}  // namespace

TEST_CASE("failure: the runner writes the event CSVs and summary figures", "[failure][output]") {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("granosim_test_failure_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  RunConfig c = pulled_lattice_config();
  c.output.curves = {"step", "broken_beams", "critical_elements"};
  c.output.curve_every = 500;
  c.output.fields = true;
  RunOptions opt;
  opt.out_dir = dir.string();
  opt.quiet = true;
  opt.threads = 2;
  REQUIRE(run_config(c, "failure_test.yaml", opt) == 0);
  std::vector<std::string> cols;
  const auto crit = read_csv((dir / "critical_elements.csv").string(), cols);
  CHECK(cols == critical_element_columns());
  const auto broken = read_csv((dir / "broken_beams.csv").string(), cols);
  CHECK(cols == broken_beam_columns());
  CHECK(!crit.empty());
  CHECK(!broken.empty());
  std::ifstream f(dir / "summary.yaml");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string summary = ss.str();
  CHECK_THAT(summary, Catch::Contains("criterion: \"hydrostatic\""));
  CHECK_THAT(summary, Catch::Contains("critical_elements: " + std::to_string(crit.size())));
  CHECK_THAT(summary, Catch::Contains("broken_beams: " + std::to_string(broken.size())));
  CHECK_THAT(summary, Catch::Contains("first_break_step: " +
                                          std::to_string(static_cast<long long>(broken[0][0]))));
  // Every beam broken by the hydrostatic criterion (code 1), each with a mode; the summary
  // counts the modes of the CSV's rows, all three named (they sum to broken_beams).
  long long by_mode[4] = {0, 0, 0, 0};
  for (const auto& row : broken) {
    CHECK(row[8] == 1.0);
    REQUIRE((row[9] >= 1.0 && row[9] <= 3.0));
    ++by_mode[static_cast<int>(row[9])];
  }
  CHECK_THAT(summary, Catch::Contains("    axial: " + std::to_string(by_mode[1]) + "\n"));
  CHECK_THAT(summary, Catch::Contains("    bending: " + std::to_string(by_mode[2]) + "\n"));
  CHECK_THAT(summary, Catch::Contains("    torsion: " + std::to_string(by_mode[3]) + "\n"));
  // The same events in fields.h5 (/events), for drawing the crack path from the HDF5 alone.
  const std::string py =
      "/usr/bin/python3 -c \"import h5py, numpy as np\n"
      "d='" +
      dir.string() +
      "'\n"
      "e=h5py.File(d+'/fields.h5','r')['events']\n"
      "c=np.loadtxt(d+'/critical_elements.csv',delimiter=',',skiprows=1,ndmin=2)\n"
      "b=np.loadtxt(d+'/broken_beams.csv',delimiter=',',skiprows=1,ndmin=2)\n"
      "assert np.array_equal(e['critical/step'][:],c[:,0]) and "
      "np.array_equal(e['critical/element'][:],c[:,2])\n"
      "assert np.array_equal(e['critical/position'][:],c[:,3:6]) and "
      "np.array_equal(e['critical/mean_stress'][:],c[:,6])\n"
      "assert np.array_equal(e['broken/beam'][:],b[:,2]) and "
      "np.array_equal(e['broken/elements'][:],b[:,3:5])\n"
      "assert np.array_equal(e['broken/midpoint'][:],b[:,5:8]) and "
      "np.array_equal(e['broken/criterion'][:],b[:,8])\n"
      "assert np.array_equal(e['broken/mode'][:],b[:,9]) and "
      "np.array_equal(e['broken/stress'][:],b[:,10])\n"
      "assert len(c) > 0 and len(b) > 0\n"
      "\"";
  CHECK(std::system(py.c_str()) == 0);
  fs::remove_all(dir);
}

// Cost of the hydrostatic stage per element-step (hidden: run with "[.failure-bench]").
TEST_CASE("failure: hydrostatic stage cost", "[.failure-bench]") {
  Simulation sim = failure_sim(sc_sample(40, 1e-6), hydro_config(1e30));
  for (auto& x : sim.el.position) x.x() *= 1.0 + 1e-4;
  sim.compute_forces();
  auto* stage = sim.find_stage<HydrostaticCriterion>();
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    const int reps = 200;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < reps; ++k) stage->after_forces(sim);
    const auto t1 = std::chrono::steady_clock::now();
    for (int k = 0; k < reps; ++k) sim.compute_forces();  // beams + gather + stage
    const auto t2 = std::chrono::steady_clock::now();
    const double per = reps * static_cast<double>(sim.el.size());
    WARN(threads << " threads: stage " << 1e9 * std::chrono::duration<double>(t1 - t0).count() / per
                 << " ns per element-step; whole force evaluation "
                 << 1e9 * std::chrono::duration<double>(t2 - t1).count() / per << " ns ("
                 << sim.el.size() << " elements, " << sim.beams.size() << " beams)");
  }
  omp_set_num_threads(omp_get_num_procs());
}

// Exact ties go to the first of axial, bending, torsion (rankine_criterion.hpp). r = 1: A = π, I =
// π/4, J = π/2, so N = π, |M| = π/4, Mt = π/2 give exactly 1 for each term.
TEST_CASE("failure: Rankine mode ties go to the first of axial, bending, torsion", "[failure]") {
  const Vec3 M(0, kPi / 4, 0);
  const BeamInternalLoads ab{kPi, M, Vec3::Zero(), 0.0};
  CHECK(rankine_stress(ab, 1.0).mode == BreakMode::axial);
  const BeamInternalLoads bt{0.0, M, Vec3::Zero(), kPi / 2};
  CHECK(rankine_stress(bt, 1.0).mode == BreakMode::bending);
  const BeamInternalLoads at{kPi, Vec3::Zero(), Vec3::Zero(), kPi / 2};
  CHECK(rankine_stress(at, 1.0).mode == BreakMode::axial);
  // Torsion is compared with the largest so far: axial 1 < torsion 2 < bending 3 is bending.
  const BeamInternalLoads atb{kPi, 3.0 * M, Vec3::Zero(), kPi};
  CHECK(rankine_stress(atb, 1.0).mode == BreakMode::bending);
}

// σ_eq ≥ σ_f breaks: the threshold itself breaks, the next double above does not.
TEST_CASE("failure: the Rankine threshold itself breaks, the next double above does not",
          "[failure]") {
  const double a = 2e-6;
  auto stretched = [&](double thr) { return loaded_pair(rankine_config(thr), a, 1e-3); };
  const Simulation probe = stretched(1e30);
  const double s = probe.find_stage<RankineCriterion>()->equivalent_stress()[0];
  REQUIRE(s > 0.0);
  const Simulation at = stretched(s);
  CHECK(at.beams.intact[0] == 0);
  const Simulation above = stretched(std::nextafter(s, std::numeric_limits<double>::infinity()));
  CHECK(above.beams.intact[0] == 1);
}

// A broken beam's stress is 0 on later evaluations and it is not broken again when another
// beam breaks later; the first break step and time are those of the earliest event.
// Chain 0–1–2 along x; beam 0 stretched beyond the threshold first, beam 1 later.
TEST_CASE("failure: Rankine stage after a break: zero stress, and a later break elsewhere",
          "[failure]") {
  const double a = 2e-6;
  Sample s = test::list_sample({Vec3::Zero(), Vec3(a, 0, 0), Vec3(2 * a, 0, 0)},
                               {0.5 * a, 0.5 * a, 0.5 * a}, {{0, 1}, {1, 2}});
  // σ_eq of a beam stretched by ε is Eε (pure tension): threshold at E · 1e-3.
  RunConfig c = rankine_config(0.5 * basic_config().beam.young_modulus * 2e-3);
  Simulation sim = failure_sim(s, c);
  auto* st = sim.find_stage<RankineCriterion>();
  sim.el.position[1].x() = a * (1.0 + 2e-3);  // beam 0 at 2e-3, beam 1 compressed
  sim.el.position[2].x() = sim.el.position[1].x() + a;
  sim.compute_forces();
  REQUIRE(sim.beams.intact == std::vector<std::uint8_t>{0, 1});
  sim.step = 1;
  sim.time = 1e-9;
  sim.el.position[2].x() = sim.el.position[1].x() + a * (1.0 + 2e-3);  // beam 1 now too
  REQUIRE_NOTHROW(sim.compute_forces());
  CHECK(st->equivalent_stress()[0] == 0.0);
  CHECK(sim.beams.intact == std::vector<std::uint8_t>{0, 0});
  CHECK(st->log().broken.size() == 2);
  CHECK(st->log().broken[1].beam == 1);
  // The first break is the earlier one.
  CHECK(st->log().first_break_step() == 0);
  CHECK(st->log().first_break_time() == 0.0);
}

// Eq. 2's symmetrisation: a pair offset across the beam carries
// a transverse force, so d ⊗ f is not symmetric. σ = sym(d ⊗ f)/(2Ω) for both elements:
// σ_xy = σ_yx = (d_x f_y + d_y f_x)/(4Ω).
TEST_CASE("failure: element stress is symmetric under a transverse beam load", "[failure]") {
  const double a = 2e-6;
  Simulation sim = failure_sim(pair_sample(a, 0.6), hydro_config(1e30));
  sim.el.position[1] = Vec3(a, 1e-3 * a, 0);
  sim.compute_forces();
  const Vec3 d = sim.el.position[1] - sim.el.position[0];
  const Vec3 f = sim.beams.load[0].force1;
  REQUIRE(std::abs(f.y()) > 1e-3 * f.norm());  // a real transverse component
  for (Index i : {0, 1}) {
    const Mat3 s = element_stress(sim, i);
    const double omega = element_volume(sim, i, StressVolume::fraction);
    const double sxy = (d.x() * f.y() + d.y() * f.x()) / (4.0 * omega);
    CHECK(s(0, 1) == Approx(sxy).epsilon(1e-12));
    CHECK(s(1, 0) == Approx(sxy).epsilon(1e-12));
  }
}

// With stable ids that are not the array indices, the events carry the ids of beam.first /
// beam.second.
TEST_CASE("failure: events carry the stable ids of the beam's first and second element",
          "[failure]") {
  const double a = 2e-6;
  auto stretched = [&](double thr) {
    return loaded_pair(hydro_config(thr), a, 1e-3, 0.0, {41, 17});
  };
  const Simulation probe = stretched(1e30);
  const Simulation sim = stretched(probe.mean_stress[0]);
  const auto& log = sim.find_stage<FailureStage>()->log();
  REQUIRE(log.critical.size() == 2);
  CHECK(log.critical[0].element_id == 41);
  CHECK(log.critical[1].element_id == 17);
  REQUIRE(log.broken.size() == 1);
  CHECK(log.broken[0].element1_id == 41);
  CHECK(log.broken[0].element2_id == 17);
}

// A beam whose load is dominated by torsion breaks with its critical element and is recorded as
// torsion. Pair along x, r = a/4: the axial stress is Eε, the torsion stress r|Mt|/J = Gψ/4 (the
// Rankine stage test above), so ε = 1e-6, ψ = 1e-3 give torsion ≈ 100× axial.
TEST_CASE("failure: a hydrostatic break records the dominant load of a twisted beam", "[failure]") {
  const double a = 2e-6;
  auto loaded = [&](double thr) { return loaded_pair(hydro_config(thr), a, 1e-6, 1e-3); };
  const Simulation probe = loaded(1e30);
  REQUIRE(probe.mean_stress[0] > 0.0);
  const Simulation sim = loaded(probe.mean_stress[0]);
  const auto& log = sim.find_stage<FailureStage>()->log();
  REQUIRE(log.broken.size() == 1);
  CHECK(log.broken[0].mode == BreakMode::torsion);
}

// Right after the stage broke the pair's beam, the loads array still holds its last load (the next
// force evaluation zeroes it), but the stress of an element is over its intact beams only
// (failure.hpp).
TEST_CASE("failure: element stress right after a break counts intact beams only", "[failure]") {
  const double a = 2e-6;
  auto stretched = [&](double thr) { return loaded_pair(hydro_config(thr), a, 1e-3); };
  const Simulation probe = stretched(1e30);
  const Simulation sim = stretched(probe.mean_stress[0]);
  REQUIRE(sim.beams.intact[0] == 0);
  REQUIRE(sim.beams.load[0].force1.norm() > 0.0);  // this step's load, still stored
  CHECK(element_stress(sim, 0).norm() == 0.0);
  CHECK(mean_stresses(sim)[0] == 0.0);
}

// With failure.volume = fraction in the config, mean_stresses(sim, sphere, out) divides by the
// sphere volume (4/3)π r³.
TEST_CASE("failure: mean_stresses uses the volume it is given", "[failure]") {
  const double a = 2e-6, eps = 1e-3;
  const Simulation sim = loaded_pair(hydro_config(1e30), a, eps);
  std::vector<double> out;
  mean_stresses(sim, StressVolume::sphere, out);
  const double r = sim.beams.ref[0].radius;
  const double EA = sim.config.beam.young_modulus * kPi * r * r;
  const double sphere = 4.0 / 3.0 * kPi * std::pow(0.5 * a, 3);
  CHECK(out[0] == Approx(a * (1.0 + eps) * EA * eps / (6.0 * sphere)).epsilon(1e-9));
}

// Events are in the order they happened, sorted by beam only within a step. Chain 0–1–2–3 (beams
// b0 = 0–1, b1 = 1–2, b2 = 2–3): step 0 stretches b2 only, so elements 2 and 3 are critical
// and b1, b2 break; step 1 stretches b0 (by 2ε), so elements 0 and 1 are critical and b0 breaks.
TEST_CASE("failure: hydrostatic events stay in step order across steps", "[failure]") {
  const double a = 2e-6, eps = 1e-3;
  Sample s = test::list_sample({Vec3::Zero(), Vec3(a, 0, 0), Vec3(2 * a, 0, 0), Vec3(3 * a, 0, 0)},
                               {0.5 * a, 0.5 * a, 0.5 * a, 0.5 * a}, {{0, 1}, {1, 2}, {2, 3}});
  s.report.volume_fraction = 0.6;
  auto probe_stress = [&]() {
    Simulation p = failure_sim(s, hydro_config(1e30));
    p.el.position[3].x() = a * (3.0 + eps);
    p.compute_forces();
    return p.mean_stress[3];
  };
  Simulation sim = failure_sim(s, hydro_config(probe_stress()));
  sim.el.position[3].x() = a * (3.0 + eps);
  sim.compute_forces();
  REQUIRE(sim.beams.intact == std::vector<std::uint8_t>{1, 0, 0});
  sim.step = 1;
  sim.el.position[0].x() = -2.0 * a * eps;  // well above the threshold
  sim.compute_forces();
  const auto& log = sim.find_stage<FailureStage>()->log();
  REQUIRE(log.broken.size() == 3);
  CHECK(log.broken[0].beam == 1);
  CHECK(log.broken[1].beam == 2);
  CHECK(log.broken[2].beam == 0);
  CHECK(log.broken[2].step == 1);
}

// io/runner.cpp write_failure and the run figures: each key holds its own figure (the
// criterion's threshold, the first break's time, the elements of a breakable: false group,
// critical elements and broken beams counted apart).
TEST_CASE("failure: summary.yaml's failure and run figures are each their own value",
          "[failure][output]") {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("granosim_test_failure_keys_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  RunConfig c = pulled_lattice_config();
  c.groups[0].breakable = false;  // the clamp: one face of the lattice
  c.output.curves = {"step"};
  c.output.curve_every = 500;
  c.output.fields = false;
  RunOptions opt;
  opt.out_dir = dir.string();
  opt.quiet = true;
  opt.threads = 1;
  REQUIRE(run_config(c, "failure_keys.yaml", opt) == 0);
  std::vector<std::string> cols;
  const auto crit = read_csv((dir / "critical_elements.csv").string(), cols);
  const auto broken = read_csv((dir / "broken_beams.csv").string(), cols);
  REQUIRE(!broken.empty());
  REQUIRE(crit.size() != broken.size());  // the two counts can be told apart
  const YAML::Node y = YAML::LoadFile((dir / "summary.yaml").string());
  const YAML::Node f = y["failure"], run = y["run"];
  CHECK(f["threshold_Pa"].as<double>() == 12e6);
  CHECK(f["critical_elements"].as<std::int64_t>() == static_cast<std::int64_t>(crit.size()));
  CHECK(f["broken_beams"].as<std::int64_t>() == static_cast<std::int64_t>(broken.size()));
  CHECK(run["critical_elements"].as<std::int64_t>() == static_cast<std::int64_t>(crit.size()));
  CHECK(run["broken_beams"].as<std::int64_t>() == static_cast<std::int64_t>(broken.size()));
  // The clamp: the lattice's 3 x 3 elements on the face x = min.
  CHECK(f["unbreakable_elements"].as<std::int64_t>() == 9);
  const auto first = f["first_break_step"].as<std::int64_t>();
  CHECK(first == static_cast<std::int64_t>(broken[0][0]));
  CHECK(first > 1);
  CHECK(f["first_break_time_s"].as<double>() ==
        Approx(static_cast<double>(first) * run["time_step_s"].as<double>()).epsilon(1e-9));
  CHECK(run["simulated_time_s"].as<double>() ==
        Approx(1000.0 * run["time_step_s"].as<double>()).epsilon(1e-9));
  // The energies at the end: those of the same run in-process.
  const Sample sample = obtain_sample(c.sample);
  Simulation sim = make_sim(sample, c);
  setup_scene(sim, sample.shape);
  sim.run();
  REQUIRE(sim.step == 1000);
  CHECK(run["kinetic_energy_J"].as<double>() == Approx(sim.kinetic_energy()).epsilon(1e-12));
  CHECK(run["elastic_energy_J"].as<double>() == Approx(elastic_energy(sim)).epsilon(1e-12));
  fs::remove_all(dir);
}

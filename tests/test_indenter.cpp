// Indenter tests (DESIGN.md 3.5; paper section 6): the Hertz law against its closed form,
// contact symmetry, neighbour list and stop rules of the IndenterStage, the indentation
// measures (contact-radius band, critical loads, cone geometry) on synthetic data, and a
// bonded block indented through the whole time loop (P ∝ δ^{3/2}).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>

#include "cli_support.hpp"
#include "core/measure/indentation.hpp"
#include "core/measure/observers.hpp"
#include "core/model/beam_law.hpp"
#include "core/model/hertz.hpp"
#include "core/scene/boundary.hpp"
#include "core/scene/indenter.hpp"
#include "core/state/error.hpp"
#include "support.hpp"

using namespace granosim;

namespace {

constexpr double kPi = std::numbers::pi;

IndenterStage& add_indenter(Simulation& sim) {
  sim.config.indenter.enabled = true;
  return *static_cast<IndenterStage*>(
      sim.add_stage(std::make_unique<IndenterStage>(sim, sim.config.indenter)));
}

// Put the indenter at travel `travel` (time = travel / v) and evaluate all forces there.
void indent_to(Simulation& sim, double travel) {
  sim.time = travel / sim.config.indenter.velocity;
  for (auto& s : sim.stages) s->prescribe(sim);
  sim.compute_forces();
}

// Contacts found by a full scan of the elements (reference for the neighbour list).
std::int64_t brute_force_contacts(const Simulation& sim, const IndenterStage& ind) {
  std::int64_t n = 0;
  for (std::size_t j = 0; j < sim.el.size(); ++j)
    n += (sim.el.position[j] - ind.centre()).norm() < ind.spec().radius + sim.el.radius[j];
  return n;
}

// The test configuration with a 5 um indenter at 1 m/s and a travel limit.
RunConfig indenter_config(double max_travel) {
  RunConfig c = test::basic_config();
  c.indenter.radius = 5e-6;
  c.indenter.velocity = 1.0;
  c.stop.max_travel = max_travel;
  return c;
}

// The index of the beam from element p to element q.
std::size_t beam_between(const Simulation& sim, std::size_t p, std::size_t q) {
  for (std::size_t b = 0; b < sim.beams.size(); ++b)
    if (static_cast<std::size_t>(sim.beams.first[b]) == p &&
        static_cast<std::size_t>(sim.beams.second[b]) == q)
      return b;
  FAIL("no beam " << p << " - " << q);
  return 0;
}

// In a 17^3 sc block of spacing a (top face 16.5a, axis x = z = 8a, cone region y >= 8a): the
// elements of the cone region within a/2 (vertically) of a 30 deg flank from a surface ring of
// radius 4a are made critical on step 1; their initial positions are returned.
std::vector<Vec3> mark_lattice_cone(Simulation& sim, double a) {
  const double slope = std::tan(30.0 * kPi / 180.0);
  std::vector<Vec3> pts;
  for (std::size_t i = 0; i < sim.el.size(); ++i) {
    const Vec3& p = sim.position0[i];
    const double rho = std::hypot(p.x() - 8.0 * a, p.z() - 8.0 * a);
    const double depth = 16.5 * a - p.y();
    if (p.y() >= 8.0 * a && rho >= 4.0 * a && std::abs(depth - (rho - 4.0 * a) * slope) < 0.5 * a) {
      sim.critical_step[i] = 1;
      pts.push_back(p);
    }
  }
  return pts;
}

// The value of summary figure `key`.
double figure(const std::vector<IndentationFigure>& figs, const std::string& key) {
  for (const auto& f : figs)
    if (f.key == key) return f.value;
  FAIL("no figure " << key);
  return 0.0;
}

}  // namespace

TEST_CASE("hertz: force law and effective constants match eq. 5-7", "[indenter]") {
  const double Ei = 1054e9, nui = 0.1, Ej = 72.5e9, nuj = 0.17;
  const double e_star = hertz_effective_modulus(Ei, nui, Ej, nuj);
  CHECK(e_star == Approx(1.0 / ((1 - nui * nui) / Ei + (1 - nuj * nuj) / Ej)).epsilon(1e-15));
  const double Ri = 10e-6, rj = 0.4e-6;
  const double r_star = hertz_effective_radius(Ri, rj);
  CHECK(1.0 / r_star == Approx(1.0 / Ri + 1.0 / rj).epsilon(1e-14));

  const Vec3 ci(1e-6, 30e-6, -2e-6);
  const Vec3 dir = Vec3(0.3, -1.0, 0.2).normalized();
  for (double h : {1e-10, 3e-9, 5e-8}) {
    const Vec3 cj = ci + (Ri + rj - h) * dir;
    const HertzContact c = hertz_contact(ci, Ri, cj, rj, e_star, r_star);
    const double f = 4.0 / 3.0 * e_star * std::sqrt(r_star * h * h * h);
    CHECK(c.overlap == Approx(h).epsilon(1e-6));
    CHECK(c.force_on_element.norm() == Approx(f).epsilon(1e-5));
    // Along the centre line, pushing the element away from the indenter.
    CHECK((c.force_on_element.normalized() - dir).norm() < 1e-12);
  }
  // Apart: no force.
  for (double gap : {1e-12, 1e-9}) {
    const HertzContact c = hertz_contact(ci, Ri, ci + (Ri + rj + gap) * dir, rj, e_star, r_star);
    CHECK(c.force_on_element.isZero());
    CHECK(c.overlap == Approx(-gap).epsilon(1e-6));  // the (negative) overlap, not 0
  }
  // Sphere on flat: a² = R δ when P = 4/3 E* √R δ^{3/2} (DESIGN.md 3.5).
  const double delta = 2e-7;
  const double P = hertz_load(e_star, Ri, delta);
  CHECK(P == Approx(4.0 / 3.0 * e_star * std::sqrt(Ri) * std::pow(delta, 1.5)));
  CHECK(hertz_contact_radius(P, Ri, e_star) == Approx(std::sqrt(Ri * delta)).epsilon(1e-12));
  CHECK(hertz_contact_radius(0.0, Ri, e_star) == 0.0);
  // No load, no approach: zero (not the cube root of a negative load, nor NaN).
  CHECK(hertz_contact_radius(-1e-3, Ri, e_star) == 0.0);
  CHECK(hertz_load(e_star, Ri, -1e-9) == 0.0);
  // Coinciding centres (a blow-up's degenerate overlap): a finite push along -y, the
  // indenting direction, of the law's magnitude at h = R_i + r_j.
  const HertzContact same = hertz_contact(ci, Ri, ci, rj, e_star, r_star);
  const double h = Ri + rj;
  CHECK(same.overlap == h);
  CHECK(same.force_on_element.x() == 0.0);
  CHECK(same.force_on_element.z() == 0.0);
  CHECK(same.force_on_element.y() ==
        Approx(-4.0 / 3.0 * e_star * std::sqrt(r_star * h * h * h)).epsilon(1e-14));
}

TEST_CASE("indenter: contact on a symmetric lattice face is central and matches Hertz",
          "[indenter]") {
  const double a = 1e-6;
  const int n = 9;
  RunConfig c = test::basic_config();
  c.indenter.radius = 5e-6;
  c.indenter.velocity = 0.5;
  Simulation sim = test::make_sim(test::cubic_sample(n, a), c);
  IndenterStage& ind = add_indenter(sim);
  // Start: above the centre of the top face, touching it.
  CHECK(ind.start().x() == Approx(4 * a));
  CHECK(ind.start().z() == Approx(4 * a));
  CHECK(ind.start().y() == Approx((n - 1) * a + 0.5 * a + c.indenter.radius));
  CHECK(ind.top_y() == Approx(8.5 * a));

  indent_to(sim, 0.3 * a);
  const IndenterMeasures& m = ind.measures();
  CHECK(m.travel == Approx(0.3 * a));
  // Overlapping: the centre element, its 4 edge and 4 diagonal neighbours (ρ = 2a is clear).
  CHECK(m.contacts == 9);
  CHECK(m.contacts == brute_force_contacts(sim, ind));
  // Reference sums by a full scan with the pure law.
  double P = 0.0;
  for (std::size_t j = 0; j < sim.el.size(); ++j) {
    const HertzContact h = hertz_contact(
        ind.centre(), c.indenter.radius, sim.el.position[j], sim.el.radius[j],
        ind.effective_modulus(), hertz_effective_radius(c.indenter.radius, sim.el.radius[j]));
    P -= h.force_on_element.y();
  }
  CHECK(m.force > 0.0);
  CHECK(m.force == Approx(P).epsilon(1e-12));
  CHECK(-m.force_on_sample.y() == Approx(m.force).epsilon(1e-15));
  // Net lateral force zero to round-off relative to P.
  CHECK(std::abs(m.force_on_sample.x()) < 1e-12 * m.force);
  CHECK(std::abs(m.force_on_sample.z()) < 1e-12 * m.force);
  // Contact radius estimates: diagonal neighbours at ρ = √2 a, all radii a/2.
  CHECK(m.contact_radius_over == Approx(std::sqrt(2.0) * a + 0.5 * a).epsilon(1e-12));
  CHECK(m.contact_radius_under == Approx(std::sqrt(2.0) * a).epsilon(1e-12));
  CHECK(m.hertz_radius ==
        Approx(std::cbrt(0.75 * m.force * c.indenter.radius / ind.effective_modulus())));
  // E* pairs the indenter with the macroscopic material, not the beams.
  CHECK(ind.effective_modulus() ==
        Approx(hertz_effective_modulus(c.indenter.young_modulus, c.indenter.poisson_ratio,
                                       c.material.young_modulus, c.material.poisson_ratio)));
  // The contact force is central: no torque on any element from the indenter (the beams
  // are unloaded, so all torques are zero).
  for (const Vec3& t : sim.el.torque) CHECK(t.isZero());
  // The neighbour list holds the vicinity only, in increasing index order.
  CHECK(ind.candidates().size() < sim.el.size() / 4);
  CHECK(std::is_sorted(ind.candidates().begin(), ind.candidates().end()));
}

TEST_CASE("indenter: neighbour list is rebuilt as the indenter moves", "[indenter]") {
  const double a = 1e-6;
  RunConfig c = test::basic_config();
  c.indenter.radius = 3e-6;
  Simulation sim = test::make_sim(test::cubic_sample(8, a), c);
  IndenterStage& ind = add_indenter(sim);
  std::int64_t rebuilds = 0;
  // Move the indenter through the (frozen) block in small steps: the list must always give
  // the brute-force contact set and be rebuilt about every margin/2 of travel.
  for (double t = 0.0; t <= 6.0 * a; t += 0.05 * a) {
    indent_to(sim, t);
    REQUIRE(ind.measures().contacts == brute_force_contacts(sim, ind));
    rebuilds = ind.rebuilds();
  }
  CHECK(ind.margin() == Approx(2.0 * 0.5 * a));
  CHECK(rebuilds >= 6.0 * a / (0.5 * ind.margin()) - 1);
  CHECK(rebuilds <= 6.0 * a / (0.5 * ind.margin()) + 2);
  // An element moved by more than margin/2 (not the indenter) also triggers a rebuild.
  const std::int64_t before = ind.rebuilds();
  sim.el.position[0] += Vec3(0.0, 0.6 * ind.margin(), 0.0);
  sim.compute_forces();
  CHECK(ind.rebuilds() == before + 1);
}

TEST_CASE("indenter: stops at max travel and on ruin after cracking", "[indenter]") {
  const double a = 1e-6;
  RunConfig c = indenter_config(0.4 * a);
  c.stop.ruin_fraction = 0.5;
  Simulation sim = test::make_sim(test::cubic_sample(5, a), c);
  IndenterStage& ind = add_indenter(sim);
  std::string reason;
  indent_to(sim, 0.2 * a);
  CHECK_FALSE(ind.wants_stop(sim, reason));
  CHECK_FALSE(ind.cracked());
  const double p02 = ind.measures().force;
  // A bottom-face element (0, 0, 3a) becomes critical: below the cone region (the upper
  // half, y >= 2a here), so the cone has not started.
  sim.step = 10;
  indent_to(sim, 0.3 * a);
  CHECK(ind.cone_floor_y() == Approx(2.0 * a));
  sim.critical_step[3] = sim.step;
  CHECK_FALSE(ind.wants_stop(sim, reason));
  CHECK_FALSE(ind.cracked());
  CHECK(ind.cone_critical_count(sim) == 0);
  // A top-face element (2a, 4a, 2a) becomes critical on the next step: cracking starts here.
  sim.step = 11;
  indent_to(sim, 0.3 * a);
  sim.critical_step[72] = sim.step;
  CHECK_FALSE(ind.wants_stop(sim, reason));
  REQUIRE(ind.cracked());
  CHECK(ind.cone_critical_count(sim) == 1);
  CHECK(ind.crack_start().step == 11);
  CHECK(ind.crack_start().force == Approx(ind.measures().force));
  const double p03 = ind.measures().force;
  CHECK(ind.peak().force == Approx(p03));
  // Unloading (the indenter taken back) below half the peak: ruin.
  sim.step = 12;
  indent_to(sim, 0.05 * a);
  CHECK(ind.measures().force < 0.5 * p03);
  CHECK(ind.wants_stop(sim, reason));
  CHECK(reason == "ruin");
  CHECK(ind.peak_after_crack().force == Approx(p03));
  CHECK(p02 < p03);
  // Travel limit.
  sim.step = 13;
  indent_to(sim, 0.41 * a);
  reason.clear();
  CHECK(ind.wants_stop(sim, reason));
  CHECK(reason == "max_travel");
  // Summary figures: P_f^min and P_f^max from the per-step bookkeeping.
  const auto figs = indentation_figures(sim, IndentationLog{});
  const auto fig = [&](const std::string& k) { return figure(figs, k); };
  CHECK(fig("critical_load_start_N") == Approx(p03));
  CHECK(fig("critical_load_start_step") == 11);
  // The load rose again after the ruin check (travel 0.41a): P_f^max is that larger load.
  const double p041 = ind.measures().force;
  CHECK(p041 > p03);
  CHECK(fig("critical_load_end_N") == Approx(p041));
  CHECK(fig("critical_load_end_step") == 13);
  CHECK(fig("peak_force_N") == Approx(p041));
  CHECK(fig("cone_at_end.critical_elements") == 2);
  CHECK(fig("cone_at_end.upper_half") == 1);
  CHECK(std::isnan(fig("cone_at_end.angle_deg")));
}

TEST_CASE("indenter: start above the bounding box centre with its gap, the per-step limit",
          "[indenter]") {
  // 5 x 3 x 2 elements of radius a/2 (one of a/4, inside): spheres' box [-a/2, 4.5a] x
  // [-a/2, 2.5a] x [-a/2, 1.5a], so the start is (2a, 2.5a + R + gap, 0.5a).
  const double a = 1e-6;
  std::vector<Vec3> pos;
  std::vector<double> radius;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 2; ++k) {
        pos.emplace_back(a * i, a * j, a * k);
        radius.push_back(i == 2 && j == 1 && k == 0 ? 0.25 * a : 0.5 * a);
      }
  RunConfig c = indenter_config(0.4 * a);
  c.indenter.gap = 0.2e-6;
  c.integrator.auto_time_step = false;  // no beams to estimate it from
  c.integrator.time_step = 1e-11;
  Simulation sim = test::make_sim(test::list_sample(pos, radius, {}), c);
  IndenterStage& ind = add_indenter(sim);
  CHECK(ind.start().x() == Approx(2.0 * a).epsilon(1e-15));
  CHECK(ind.start().y() == Approx(2.5 * a + 5e-6 + 0.2e-6).epsilon(1e-15));
  CHECK(ind.start().z() == Approx(0.5 * a).epsilon(1e-15));
  CHECK(ind.top_y() == Approx(2.5 * a).epsilon(1e-15));
  // In the gap: no contact, and the load is +0 (no "-0" in a curve row).
  indent_to(sim, 0.1e-6);
  CHECK(ind.measures().contacts == 0);
  CHECK(ind.measures().force == 0.0);
  CHECK_FALSE(std::signbit(ind.measures().force));
  // Progress is travel over the travel limit; without a limit it is unknown (-1).
  CHECK(ind.progress(sim) == Approx(0.25).epsilon(1e-12));
  std::string reason;
  indent_to(sim, 0.995 * 0.4 * a);
  CHECK_FALSE(ind.wants_stop(sim, reason));
  indent_to(sim, 1.005 * 0.4 * a);
  CHECK(ind.wants_stop(sim, reason));
  CHECK(reason == "max_travel");
  // Exactly at the travel limit: stop.
  sim.config.stop.max_travel = ind.start().y() - ind.centre().y();
  CHECK(ind.wants_stop(sim, reason));
  sim.config.stop.max_travel = std::numeric_limits<double>::infinity();
  CHECK(ind.progress(sim) == -1.0);
  // 0.05a past the gap: the two top elements at (2a, 2a, 0) and (2a, 2a, a) touch, at
  // rho = a/2 from the axis (x = 2a, z = 0.5a): over-estimate a, under-estimate a/2.
  indent_to(sim, 0.2e-6 + 0.05 * a);
  CHECK(ind.measures().contacts == 2);
  CHECK(ind.measures().contact_radius_over == Approx(a).epsilon(1e-12));
  CHECK(ind.measures().contact_radius_under == Approx(0.5 * a).epsilon(1e-12));
  const auto figs = indentation_figures(sim, IndentationLog{});
  const auto fig = [&](const std::string& k) { return figure(figs, k); };
  CHECK(fig("axis_x_m") == Approx(2.0 * a).epsilon(1e-15));
  CHECK(fig("axis_z_m") == Approx(0.5 * a).epsilon(1e-15));
  CHECK(fig("top_y_m") == Approx(2.5 * a).epsilon(1e-15));

  // The indenter may move at most 1 % of the smallest element radius (a/4) per step.
  const double limit = 0.01 * 0.25 * a / sim.dt;
  IndenterSpec spec = c.indenter;
  spec.velocity = 0.99 * limit;
  CHECK_NOTHROW(IndenterStage(sim, spec));
  spec.velocity = -0.99 * limit;
  CHECK_NOTHROW(IndenterStage(sim, spec));
  spec.velocity = 1.1 * limit;
  CHECK_THROWS_WITH(
      IndenterStage(sim, spec),
      Catch::Contains("indenter.velocity") &&
          Catch::Contains("more than 1 % of the smallest element radius (2.5e-07 m)"));

  // One contact, off the axis: two elements, the indenter above x = a/2, the higher one (at
  // x = a, 0.3a up) touches first: over-estimate a, under-estimate a/2 (its distance).
  RunConfig c2 = c;
  c2.indenter.gap = 0.0;
  Simulation two = test::make_sim(
      test::list_sample({Vec3(0, 0, 0), Vec3(a, 0.3 * a, 0)}, {0.5 * a, 0.5 * a}, {}), c2);
  IndenterStage& one = add_indenter(two);
  CHECK(one.start().x() == Approx(0.5 * a).epsilon(1e-15));
  indent_to(two, 0.1 * a);
  CHECK(one.measures().contacts == 1);
  CHECK(one.measures().contact_radius_over == Approx(a).epsilon(1e-12));
  CHECK(one.measures().contact_radius_under == Approx(0.5 * a).epsilon(1e-12));
}

TEST_CASE("indenter: the cone's start, peak and ruin bookkeeping", "[indenter]") {
  const double a = 1e-6;
  RunConfig c = indenter_config(a);
  c.stop.ruin_fraction = 0.5;
  // 5 x 5 x 5, cone region y >= 2a (index (i * 5 + j) * 5 + k, y = j a).
  const auto at = [](int i, int j, int k) { return static_cast<std::size_t>((i * 5 + j) * 5 + k); };
  // Catch runs the case once per section: each starts from a fresh block.
  Simulation sim = test::make_sim(test::cubic_sample(5, a), c);
  IndenterStage& ind = add_indenter(sim);
  std::string reason;
  // The load on step `step` at travel `travel`.
  const auto load_at = [&](std::int64_t step, double travel) {
    sim.step = step;
    indent_to(sim, travel);
    return ind.measures().force;
  };
  SECTION("a critical element of step 0 in the cone starts it") {
    indent_to(sim, 0.1 * a);
    sim.critical_step[at(2, 4, 2)] = 0;
    CHECK_FALSE(ind.wants_stop(sim, reason));
    CHECK(ind.cracked());
    CHECK(ind.crack_start().step == 0);
    CHECK(ind.cone_critical_count(sim) == 1);
  }
  SECTION("with critical elements (hydrostatic), broken beams do not start the cone") {
    indent_to(sim, 0.1 * a);
    sim.critical_step[at(2, 0, 2)] = 0;                         // below the cone region
    sim.beams.intact[beam_between(sim, at(2, 3, 2), at(2, 4, 2))] = 0;  // both ends in it
    CHECK_FALSE(ind.wants_stop(sim, reason));
    CHECK_FALSE(ind.cracked());
  }
  SECTION("without critical elements (rankine), a broken beam with both ends in the cone") {
    load_at(1, 0.1 * a);
    sim.beams.intact[beam_between(sim, at(2, 1, 2), at(2, 2, 2))] = 0;  // one end below y = 2a
    CHECK_FALSE(ind.wants_stop(sim, reason));
    CHECK_FALSE(ind.cracked());
    load_at(2, 0.1 * a);
    sim.beams.intact[beam_between(sim, at(2, 2, 2), at(2, 3, 2))] = 0;
    CHECK_FALSE(ind.wants_stop(sim, reason));
    CHECK(ind.cracked());
    CHECK(ind.crack_start().step == 2);
  }
  SECTION("the peak is the first step of the largest load; no ruin without a crack") {
    const double p03 = load_at(1, 0.3 * a);
    load_at(2, 0.3 * a);  // the same load again
    CHECK(ind.peak().step == 1);
    // Unloaded far below half the peak without a crack: an uncracked block that unloads is
    // not ruined.
    load_at(3, 0.02 * a);
    CHECK(ind.measures().force < 0.1 * p03);
    CHECK_FALSE(ind.wants_stop(sim, reason));
  }
  SECTION("a crack below an earlier peak: P_f^max starts at the crack, ruin from the peak") {
    const double p035 = load_at(1, 0.35 * a);
    const double p03 = load_at(2, 0.3 * a);
    sim.critical_step[at(2, 4, 2)] = 2;
    CHECK_FALSE(ind.wants_stop(sim, reason));
    REQUIRE(ind.cracked());
    CHECK(ind.peak_after_crack().force == ind.crack_start().force);
    CHECK(ind.peak_after_crack().step == 2);
    CHECK(ind.peak().step == 1);
    // Between half the load at the crack and half the peak: ruin (against the peak).
    const double p = load_at(3, 0.26 * a);
    INFO("P(0.35a) " << p035 << " N, P(0.3a) " << p03 << " N, P(0.26a) " << p << " N");
    REQUIRE(p > 0.5 * p03);
    REQUIRE(p < 0.5 * p035);
    CHECK(ind.wants_stop(sim, reason));
    CHECK(reason == "ruin");
  }
  SECTION("ruin: below the fraction of the peak load, not of the load at the crack") {
    const double p01 = load_at(1, 0.1 * a);
    sim.critical_step[at(2, 4, 2)] = 1;
    CHECK_FALSE(ind.wants_stop(sim, reason));
    REQUIRE(ind.cracked());
    const double p03 = load_at(2, 0.3 * a);
    CHECK_FALSE(ind.wants_stop(sim, reason));
    const double p02 = load_at(3, 0.2 * a);
    INFO("P(0.1a) " << p01 << " N, P(0.2a) " << p02 << " N, P(0.3a) " << p03 << " N");
    REQUIRE(p02 > 0.5 * p01);
    REQUIRE(p02 < 0.5 * p03);
    CHECK(ind.wants_stop(sim, reason));
    CHECK(reason == "ruin");
  }
}

TEST_CASE("indentation figures: travels, zone end and the cone's points from the run",
          "[indenter]") {
  const double a = 1e-6;
  RunConfig c = indenter_config(a);
  Simulation sim = test::make_sim(test::cubic_sample(5, a), c);
  IndenterStage& ind = add_indenter(sim);
  const auto at = [](int i, int j, int k) { return static_cast<std::size_t>((i * 5 + j) * 5 + k); };
  IndentationLog log;
  const auto step_to = [&](std::int64_t step, double travel) {
    sim.step = step;
    indent_to(sim, travel);
    log.record(sim);
  };
  const auto figures = [&] {
    return [figs = indentation_figures(sim, log)](const std::string& k) { return figure(figs, k); };
  };
  // The largest load comes before the crack (the peak, not P_f^max); a bottom-face element
  // (below the cone region) turns critical on step 1.
  step_to(0, 0.05 * a);  // the axis element alone in contact: Hertz within the band
  step_to(0, 0.55 * a);
  const double p055 = ind.measures().force;
  sim.critical_step[at(2, 0, 2)] = 1;
  step_to(1, 0.1 * a);
  step_to(2, 0.2 * a);
  // The cone starts on step 2 at the axis element of the top face; a second top-face element
  // at rho = 2a turns critical on step 3 and one at rho = 2.83a (y = 3a) on step 4.
  sim.critical_step[at(2, 4, 2)] = 2;
  const double contact_start = ind.measures().contact_radius_over;
  step_to(3, 0.5 * a);  // the peak: P_f^max
  sim.critical_step[at(4, 4, 2)] = 3;
  const double p05 = ind.measures().force, contact_end = ind.measures().contact_radius_over;
  step_to(4, 0.49 * a);
  sim.critical_step[at(0, 3, 0)] = 4;
  REQUIRE(ind.measures().force > 0.9 * p05);
  // Contact radius (over-estimate) at the crack's start 1.91a, at P_f^max 2.74a: the element
  // at rho = 2a lies in the contact zone of P_f^max, the one at 2.83a outside.
  REQUIRE(contact_start < 2.0 * a);
  REQUIRE(contact_end > 2.0 * a);
  REQUIRE(contact_end < 2.8 * a);
  {
    const auto fig = figures();
    CHECK(fig("critical_load_start_travel_m") == Approx(0.2 * a).epsilon(1e-9));
    CHECK(fig("critical_load_end_travel_m") == Approx(0.5 * a).epsilon(1e-9));
    CHECK(fig("critical_load_end_step") == 3);
    CHECK(fig("critical_load_end_contact_radius_m") == contact_end);
    CHECK(fig("peak_travel_m") == Approx(0.55 * a).epsilon(1e-9));
    CHECK(fig("peak_step") == 0);
    CHECK(fig("peak_force_N") == p055);
    CHECK(fig("critical_load_end_N") == p05);
    CHECK(p05 < p055);
    CHECK(fig("final_travel_m") == Approx(0.49 * a).epsilon(1e-9));
    CHECK(fig("final_force_N") == ind.measures().force);
    // The Hertz band counts the rows before the cone's first critical element (the bottom
    // face's does not end them): the four rows of steps 0, 1 and 2.
    const IndentationCurve& cv = log.curve();
    std::size_t inside = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      INFO("row " << k << ": under " << cv.under[k] << ", Hertz " << cv.hertz[k] << ", over "
                  << cv.over[k]);
      inside += cv.under[k] <= cv.hertz[k] && cv.hertz[k] <= cv.over[k] ? 1 : 0;
    }
    CHECK(inside == 1);
    CHECK(fig("hertz_band_rows") == 4);
    CHECK(fig("hertz_band_share") == 0.25);
    // Rows before P_f^max had smaller loads: only later ones (or the final state) end the zone.
    CHECK(fig("cone_zone_ended") == 0.0);
    // At P_f^max: the three elements critical by step 3; at the end: all four, three of
    // them in the upper half, of which only the one outside the contact zone of P_f^max is
    // a fitted point.
    CHECK(fig("cone_at_critical_load_end.critical_elements") == 3);  // with the bottom's
    CHECK(fig("cone_at_end.critical_elements") == 4);
    CHECK(fig("cone_at_end.upper_half") == 3);
    CHECK(fig("cone_at_end.points_used") == 1);
  }
  // The final state (not a curve row) 82 % of P_f^max: the zone has ended (below 90 %).
  sim.step = 5;
  indent_to(sim, 0.46 * a);
  const double ratio = ind.measures().force / p05;
  INFO("P / P_f^max = " << ratio);
  REQUIRE(ratio > 0.8);
  REQUIRE(ratio < 0.9);
  CHECK(figures()("cone_zone_ended") == 1.0);
  // The cone region is that of the initial positions: an element moved below the half
  // height still counts in the upper half.
  sim.el.position[at(2, 4, 2)].y() = 0.5 * a;
  CHECK(figures()("cone_at_end.upper_half") == 3);
}

TEST_CASE("indentation figures: a 30 deg cone of critical lattice elements is measured",
          "[indenter]") {
  // A 17^3 sc block of spacing a (top face 16.5a, axis x = z = 8a, cone region y >= 8a).
  // The elements within a/2 (vertically) of a 30 deg flank from a surface ring of radius 4a
  // are made critical; the figures fit them in 8 sectors with the mean element radius a/2
  // (the surface layer one diameter, a, deep).
  const double a = 1e-6;
  const int n = 17;
  RunConfig c = indenter_config(a);
  Simulation sim = test::make_sim(test::cubic_sample(n, a), c);
  IndenterStage& ind = add_indenter(sim);
  REQUIRE(ind.cone_floor_y() == Approx(8.0 * a));
  sim.step = 1;
  indent_to(sim, 0.1 * a);  // contact zone 1.5a
  const auto marked = static_cast<std::int64_t>(mark_lattice_cone(sim, a).size());
  const auto figs = indentation_figures(sim, IndentationLog{});
  const auto fig = [&](const std::string& k) { return figure(figs, k); };
  INFO(marked << " critical: angle " << fig("cone_at_end.angle_deg") << " deg, diameter "
              << fig("cone_at_end.surface_diameter_m") << " m");
  CHECK(fig("cone_at_end.critical_elements") == static_cast<double>(marked));
  CHECK(fig("cone_at_end.sectors_used") == 8);
  // The lattice's steps (a) against the flank's depth range (about 4a): a few degrees
  // (measured 28.9 deg and 8.13a).
  CHECK(fig("cone_at_end.angle_deg") == Approx(30.0).margin(3.0));
  CHECK(fig("cone_at_end.surface_diameter_m") == Approx(8.0 * a).margin(a));
}

// The cone is fitted with the mean radius of all the sample's elements (its surface layer is
// one mean diameter deep and the crack ends at a gap of four): here the lower half's elements
// are larger (1.1375a against a/2), so the mean radius, 0.8a, is neither the cone's elements'
// radius nor the first element's, and only a fit with the mean gives the figures.
TEST_CASE("indentation figures: the cone is fitted with the mean element radius", "[indenter]") {
  const double a = 1e-6;
  const int n = 17;
  Sample sample = test::cubic_sample(n, a);
  for (std::size_t i = 0; i < sample.position.size(); ++i)
    if (sample.position[i].y() < 7.5 * a) sample.radius[i] = 1.1375 * a;  // 8 of 17 layers
  double mean_radius = 0.0;
  for (double r : sample.radius) mean_radius += r;
  mean_radius /= static_cast<double>(sample.radius.size());
  REQUIRE(mean_radius == Approx(0.8 * a).epsilon(1e-12));
  RunConfig c = indenter_config(a);
  Simulation sim = test::make_sim(sample, c);
  IndenterStage& ind = add_indenter(sim);
  sim.step = 1;
  indent_to(sim, 0.1 * a);
  const std::vector<Vec3> pts = mark_lattice_cone(sim, a);
  const auto figs = indentation_figures(sim, IndentationLog{});
  const auto fig = [&](const std::string& k) { return figure(figs, k); };
  REQUIRE(ind.peak_after_crack().reached);
  REQUIRE(ind.top_y() == Approx(16.5 * a).epsilon(1e-12));
  const auto cone_with = [&](double radius) {
    return measure_cone(pts, ind.start(), ind.top_y(), ind.peak_after_crack().contact_radius_over,
                        radius, 8);
  };
  const ConeGeometry with_mean = cone_with(mean_radius);
  const ConeGeometry with_cone_radius = cone_with(0.5 * a);
  INFO("mean radius: angle " << with_mean.angle_deg << " deg, diameter "
                             << with_mean.surface_diameter << " m; radius a/2: angle "
                             << with_cone_radius.angle_deg << " deg, diameter "
                             << with_cone_radius.surface_diameter << " m");
  // The case can tell the radii apart: the 1.5a-deep layer is flank for a/2, surface for 0.8a.
  REQUIRE(with_mean.surface_diameter != with_cone_radius.surface_diameter);
  CHECK(fig("cone_at_end.points_used") == static_cast<double>(with_mean.points_used));
  CHECK(fig("cone_at_end.sectors_used") == static_cast<double>(with_mean.sectors_used));
  CHECK(fig("cone_at_end.angle_deg") == with_mean.angle_deg);
  CHECK(fig("cone_at_end.length_m") == with_mean.length);
  CHECK(fig("cone_at_end.surface_diameter_m") == with_mean.surface_diameter);
  CHECK(fig("cone_at_end.surface_diameter_spread_m") == with_mean.surface_diameter_spread);
}

TEST_CASE("indenter: observer columns and their errors", "[indenter]") {
  RunConfig c = test::basic_config();
  Simulation sim = test::make_sim(test::cubic_sample(3, 1e-6), c);
  CHECK_THROWS_AS(make_columns({"indenter"}, sim), UserError);
  add_indenter(sim);
  indent_to(sim, 0.02e-6);  // the centre element only (its neighbours lie 0.05 um lower)
  const auto cols = make_columns({"indenter"}, sim);
  REQUIRE(cols.size() == 6);
  const char* names[] = {
      "travel_m",      "force_N", "contacts", "contact_radius_over_m", "contact_radius_under_m",
      "hertz_radius_m"};
  for (std::size_t k = 0; k < 6; ++k) CHECK(cols[k].name == names[k]);
  const auto& m = sim.find_stage<IndenterStage>()->measures();
  CHECK(cols[0].value(sim) == m.travel);
  CHECK(cols[1].value(sim) == m.force);
  CHECK(cols[2].value(sim) == 1.0);
  CHECK(cols[5].value(sim) == m.hertz_radius);
}

TEST_CASE("observers: every curve column reads its own quantity", "[indenter]") {
  const double a = 1e-6;
  RunConfig c = indenter_config(std::numeric_limits<double>::infinity());
  c.groups = {test::face_group("top", 1, +1, 0.6 * a, {false, false, false})};
  Simulation sim = test::make_sim(test::cubic_sample(3, a), c);
  sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
  IndenterStage& ind = add_indenter(sim);
  const Group& top = *sim.find_stage<BoundaryStage>()->find("top");
  REQUIRE(top.members.size() == 9);
  // A deformed state: the top layer moved by distinct amounts per axis and element, element 4
  // twisted (its beams bend and twist), element 0 moving; the beam of 4 and 5 broken, elements 0
  // and 5 critical (0 from step 0).
  for (std::size_t k = 0; k < top.members.size(); ++k)
    sim.el.position[static_cast<std::size_t>(top.members[k])] +=
        Vec3(1.0, -2.0, 3.0) * 1e-9 * static_cast<double>(k + 1);
  sim.el.orientation[4] = Quat(Eigen::AngleAxisd(0.01, Vec3(0.3, 1.0, -0.2).normalized()));
  sim.el.velocity[0] = Vec3(0.1, 0.0, 0.0);
  const std::size_t broken = beam_between(sim, 4, 5);
  sim.beams.intact[broken] = 0;
  sim.critical_step[0] = 0;
  sim.critical_step[5] = 7;
  sim.step = 12;
  indent_to(sim, 0.1 * a);
  REQUIRE(ind.measures().contacts > 0);
  const auto cols =
      make_columns({"step", "time", "kinetic_energy", "elastic_energy", "broken_beams",
                    "critical_elements", "indenter", "group_force:top", "group_displacement:top"},
                   sim);
  const std::vector<std::string> names = {"step",
                                          "time_s",
                                          "kinetic_energy_J",
                                          "elastic_energy_J",
                                          "broken_beams",
                                          "critical_elements",
                                          "travel_m",
                                          "force_N",
                                          "contacts",
                                          "contact_radius_over_m",
                                          "contact_radius_under_m",
                                          "hertz_radius_m",
                                          "top_force_x_N",
                                          "top_force_y_N",
                                          "top_force_z_N",
                                          "top_displacement_x_m",
                                          "top_displacement_y_m",
                                          "top_displacement_z_m"};
  REQUIRE(cols.size() == names.size());
  std::vector<double> v;
  for (std::size_t k = 0; k < cols.size(); ++k) {
    CHECK(cols[k].name == names[k]);
    v.push_back(cols[k].value(sim));
  }
  // Independent values.
  double elastic = 0.0;
  for (std::size_t b = 0; b < sim.beams.size(); ++b) {
    if (!sim.beams.intact[b]) continue;
    const auto i = static_cast<std::size_t>(sim.beams.first[b]);
    const auto j = static_cast<std::size_t>(sim.beams.second[b]);
    elastic += beam_loads({sim.el.position[i], sim.el.orientation[i].toRotationMatrix()},
                          {sim.el.position[j], sim.el.orientation[j].toRotationMatrix()},
                          sim.beams.ref[b], sim.beam_material)
                   .energy;
  }
  Vec3 force = Vec3::Zero(), moved = Vec3::Zero();
  for (Index m : top.members) {
    const auto u = static_cast<std::size_t>(m);
    force += sim.el.force[u];
    moved += sim.el.position[u] - sim.position0[u];
  }
  moved /= static_cast<double>(top.members.size());
  const IndenterMeasures& m = ind.measures();
  CHECK(v[0] == 12.0);
  CHECK(v[1] == sim.time);
  CHECK(v[2] == sim.kinetic_energy());
  CHECK(v[2] > 0.0);
  CHECK(v[3] == Approx(elastic).epsilon(1e-12));
  CHECK(v[3] > 0.0);
  CHECK(v[4] == 1.0);
  CHECK(v[5] == 2.0);
  CHECK(v[6] == m.travel);
  CHECK(v[7] == m.force);
  CHECK(v[8] == static_cast<double>(m.contacts));
  CHECK(v[9] == m.contact_radius_over);
  CHECK(v[10] == m.contact_radius_under);
  CHECK(v[11] == m.hertz_radius);
  CHECK(v[9] > v[10]);
  CHECK(v[11] != v[10]);
  for (int k = 0; k < 3; ++k) {
    CHECK(v[12 + static_cast<std::size_t>(k)] == Approx(force[k]).epsilon(1e-12));
    CHECK(v[15 + static_cast<std::size_t>(k)] == Approx(moved[k]).epsilon(1e-12));
  }
  CHECK(moved.x() == Approx(5e-9));  // the mean of 1 .. 9 nm
  // The broken beam's energy is left out (it is not zero: element 4 is twisted).
  const BeamLoads lost = beam_loads({sim.el.position[4], sim.el.orientation[4].toRotationMatrix()},
                                    {sim.el.position[5], sim.el.orientation[5].toRotationMatrix()},
                                    sim.beams.ref[broken], sim.beam_material);
  CHECK(lost.energy > 1e-6 * elastic);
  CHECK_THROWS_WITH(make_columns({"group_force:bottom"}, sim),
                    Catch::Contains("no boundary group named 'bottom'"));
}

TEST_CASE("indentation: contact-radius band share and critical loads on curves", "[indenter]") {
  // Rows: no contact, 3 inside the band, 1 above it, 1 below it, then cracking (ignored).
  const std::vector<double> contacts{0, 1, 3, 7, 7, 8, 9, 9};
  const std::vector<double> under{0, 0.1, 0.2, 0.5, 0.6, 0.7, 0.7, 0.1};
  const std::vector<double> over{0, 0.5, 0.6, 0.9, 0.7, 1.0, 1.1, 0.2};
  const std::vector<double> hertz{0, 0.3, 0.4, 0.6, 0.8, 0.65, 0.9, 0.9};
  const std::vector<double> critical{0, 0, 0, 0, 0, 0, 2, 5};
  const ContactRadiusAgreement a = contact_radius_agreement(contacts, under, over, hertz, critical);
  CHECK(a.rows == 5);
  CHECK(a.inside == 3);
  CHECK(a.share == Approx(0.6));
  // The band's edges belong to it.
  const ContactRadiusAgreement edges =
      contact_radius_agreement({3, 3}, {0.2, 0.2}, {0.6, 0.6}, {0.2, 0.6}, {0, 0});
  CHECK(edges.inside == 2);

  // Fig. 15 shape: loading, cone (slow growth, load rising), ruin (fast growth, load falling).
  std::vector<double> step, force, crit;
  for (int i = 0; i <= 100; ++i) {
    step.push_back(100.0 * i);
    double p, n;
    if (i < 40) {
      p = 0.1 * i / 40.0, n = 0;
    } else if (i <= 70) {
      p = 0.1 + 0.2 * (i - 40) / 30.0 + 0.004 * ((i % 3) - 1), n = (i - 39);
    } else {
      p = 0.3 * std::max(0.0, 1.0 - (i - 70) / 15.0), n = 31 + 40.0 * (i - 70);
    }
    force.push_back(p);
    crit.push_back(n);
  }
  const CriticalLoads cl = critical_loads(step, force, crit);
  REQUIRE(cl.cracked);
  CHECK(cl.min_step == 4000);
  CHECK(cl.min_force == Approx(0.1));
  CHECK(cl.max_step == 7000);
  CHECK(cl.max_force == Approx(0.3 + 0.004 * ((70 % 3) - 1)));
  CHECK(cl.ended);
  // Critical count 1 → 31 over the cone's 3 000 steps, 31 → 1 231 over the ruin's 3 000:
  // rates 0.01 and 0.4 per step.
  CHECK(cl.growth_ratio == Approx(40.0).epsilon(1e-12));
  // Stopped inside the cone zone: P_f^max is the last load and the zone has not ended.
  const std::vector<double> s2(step.begin(), step.begin() + 60);
  const std::vector<double> f2(force.begin(), force.begin() + 60);
  const std::vector<double> c2(crit.begin(), crit.begin() + 60);
  const CriticalLoads open = critical_loads(s2, f2, c2);
  CHECK_FALSE(open.ended);
  CHECK(open.max_row >= 57);
  // P_f^max is the largest load at or after the first critical row (a larger load before
  // it does not count); the zone has ended once a later row is below 90 % of it.
  const CriticalLoads later = critical_loads({0, 1, 2, 3}, {0.5, 0.1, 0.2, 0.185}, {0, 1, 2, 3});
  CHECK(later.max_step == 2);
  CHECK(later.max_force == 0.2);
  CHECK_FALSE(later.ended);
  CHECK(critical_loads({0, 1, 2, 3}, {0.5, 0.1, 0.2, 0.17}, {0, 1, 2, 3}).ended);
  // Ties: the earliest row.
  CHECK(critical_loads({0, 1, 2, 3, 4}, {0.1, 0.2, 0.3, 0.3, 0.2}, {0, 1, 2, 3, 4}).max_step == 2);
  // No growth of the critical count in the cone zone: the growth ratio is undefined (NaN).
  CHECK(std::isnan(
      critical_loads({0, 1, 2, 3, 4}, {0.1, 0.2, 0.3, 0.2, 0.1}, {0, 2, 2, 5, 9}).growth_ratio));
  // Never cracked.
  const CriticalLoads none = critical_loads({0, 1}, {0.1, 0.2}, {0, 0});
  CHECK_FALSE(none.cracked);
  CHECK(std::isnan(none.max_force));
}

namespace {

// Points on a Hertzian cone (paper Fig. 11): flank from the surface ring of diameter d down
// to length l along the flank at `angle` to the surface, about the vertical axis through
// `axis`; per sector 40 flank positions including both ends, plus `noise` (normal, per
// coordinate) and a share of outliers scattered over the cone's box and the contact zone.
std::vector<Vec3> cone_points(const Vec3& axis, double top_y, double angle_deg, double d, double l,
                              double noise, double outlier_share, int sectors, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  const double ang = angle_deg * kPi / 180.0;
  std::vector<Vec3> pts;
  const int per = 40;
  for (int k = 0; k < sectors; ++k)
    for (int i = 0; i < per; ++i) {
      const double s = l * i / (per - 1);
      const double phi = -kPi + 2.0 * kPi * (k + 0.05 + 0.9 * u(rng)) / sectors;
      const double rho = 0.5 * d + s * std::cos(ang);
      const double depth = s * std::sin(ang);
      Vec3 p(axis.x() + rho * std::cos(phi), top_y - depth, axis.z() + rho * std::sin(phi));
      if (noise > 0) p += noise * Vec3(g(rng), g(rng), g(rng));
      pts.push_back(p);
    }
  const auto n_out = static_cast<int>(outlier_share * static_cast<double>(pts.size()));
  for (int i = 0; i < n_out; ++i) {
    const double phi = 2.0 * kPi * u(rng);
    const double rho = 0.5 * d + u(rng) * l * std::cos(ang);
    const double depth = u(rng) * l * std::sin(ang);
    pts.emplace_back(axis.x() + rho * std::cos(phi), top_y - depth, axis.z() + rho * std::sin(phi));
  }
  // Critical elements in the contact zone (left out by the measure).
  for (int i = 0; i < 30; ++i) {
    const double phi = 2.0 * kPi * u(rng);
    const double rho = 2.5e-6 * u(rng);
    pts.emplace_back(axis.x() + rho * std::cos(phi), top_y - 3e-6 * u(rng),
                     axis.z() + rho * std::sin(phi));
  }
  return pts;
}

}  // namespace

TEST_CASE("indentation: cone geometry of a known cone is recovered", "[indenter]") {
  const Vec3 axis(20e-6, 0.0, 20e-6);
  const double top = 20e-6, d = 13.5e-6, l = 8e-6, r = 0.25e-6;
  SECTION("exact points") {
    const auto pts = cone_points(axis, top, 30.0, d, l, 0.0, 0.0, 8, 1);
    const ConeGeometry g = measure_cone(pts, axis, top, 2.6e-6, r, 8);
    CHECK(g.sectors_used == 8);
    CHECK(g.points_used == 8 * 40);
    // The 5 shallowest of each sector's 40 lie within one element diameter (0.5 um) of the
    // surface: they give the surface diameter, not the flank fit.
    CHECK(g.inliers == 8 * 35);
    CHECK(g.angle_deg == Approx(30.0).epsilon(1e-9));
    CHECK(g.angle_spread_deg < 1e-7);
    CHECK(g.length == Approx(l).epsilon(1e-9));
    CHECK(g.surface_diameter == Approx(d).epsilon(1e-9));
    CHECK(g.length_spread < 1e-9 * l);
    CHECK(g.surface_diameter_spread < 1e-9 * d);
  }
  SECTION("sectors of two lengths and diameters: the spreads") {
    // Even sectors from a cone of length 8 um and surface diameter 13.5 um, odd ones from
    // one of 6 um and 11.5 um: each spread is the sample standard deviation of four values
    // 1 um above and four 1 um below the mean, sqrt(8 / 7) um.
    const auto a = cone_points(axis, top, 30.0, d, l, 0.0, 0.0, 8, 1);
    const auto b = cone_points(axis, top, 30.0, d - 2e-6, l - 2e-6, 0.0, 0.0, 8, 2);
    const auto sector = [&](const Vec3& p) {
      const double phi = std::atan2(p.z() - axis.z(), p.x() - axis.x());
      return static_cast<int>(std::floor((phi + kPi) / (2.0 * kPi) * 8.0));
    };
    std::vector<Vec3> pts;
    for (const Vec3& p : a)
      if (sector(p) % 2 == 0) pts.push_back(p);
    for (const Vec3& p : b)
      if (sector(p) % 2 == 1) pts.push_back(p);
    const ConeGeometry g = measure_cone(pts, axis, top, 2.6e-6, r, 8);
    CHECK(g.sectors_used == 8);
    CHECK(g.angle_spread_deg < 1e-7);
    CHECK(g.length == Approx(l - 1e-6).epsilon(1e-9));
    CHECK(g.length_spread == Approx(std::sqrt(8.0 / 7.0) * 1e-6).epsilon(1e-6));
    CHECK(g.surface_diameter_spread == Approx(std::sqrt(8.0 / 7.0) * 1e-6).epsilon(1e-6));
  }
  SECTION("noise and 15 % outliers") {
    for (double angle : {30.0, 22.0, 40.0}) {
      const auto pts = cone_points(axis, top, angle, d, l, 0.02e-6, 0.15, 8, 7);
      const ConeGeometry g = measure_cone(pts, axis, top, 2.6e-6, r, 8);
      INFO("angle " << angle << ": measured " << g.angle_deg << " +- " << g.angle_spread_deg
                    << " deg, length " << g.length << ", diameter " << g.surface_diameter
                    << ", inliers " << g.inliers << " of " << g.points_used);
      CHECK(g.sectors_used == 8);
      CHECK(g.angle_deg == Approx(angle).margin(0.3));
      CHECK(g.angle_spread_deg < 0.5);
      CHECK(g.length == Approx(l).epsilon(0.02));
      CHECK(g.surface_diameter == Approx(d).epsilon(0.01));
      CHECK(g.length_spread < 0.05 * l);
      CHECK(g.surface_diameter_spread < 0.02 * d);
      // The flank points below the surface layer (one element diameter), about 5 % lost to
      // the noise across that depth or to the outliers' pull.
      int flank = 0;
      for (int i = 0; i < 40; ++i)
        flank += l * i / 39.0 * std::sin(angle * kPi / 180.0) > 2.0 * r ? 1 : 0;
      CHECK(g.inliers >= static_cast<std::size_t>(8 * flank * 95 / 100));
    }
  }
  SECTION("a surface layer, a crack beyond a gap and two sectors crossed by a median crack") {
    // What the paper deck's critical elements hold besides the cone at P_f^max: the surface
    // layer's critical elements around the ring, the side faces' cracks further along the
    // flank's line, and a median crack through the axis that fills the (rho, depth) plane of
    // the sectors it crosses. The cone is exact, so every part of the rule shows: an angle
    // pulled by the layer, a length that runs on past the gap, or a mean over the crossed
    // sectors would each miss by more than the tolerances.
    auto pts = cone_points(axis, top, 30.0, d, l, 0.0, 0.0, 8, 3);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double ang = 30.0 * kPi / 180.0;
    const auto at = [&](double rho, double depth, double phi) {
      return Vec3(axis.x() + rho * std::cos(phi), top - depth, axis.z() + rho * std::sin(phi));
    };
    for (int k = 0; k < 8; ++k) {
      const auto phi = [&] { return -kPi + 2.0 * kPi * (k + 0.05 + 0.9 * u(rng)) / 8.0; };
      for (int i = 0; i < 25; ++i)  // the surface layer, symmetric about the ring
        pts.push_back(at(0.5 * d + 4e-6 * (u(rng) - 0.5), 0.0, phi()));
      for (int i = 0; i < 10; ++i) {  // on the flank's line, 4 um past its end
        const double s = l + 4e-6 + 2e-6 * u(rng);
        pts.push_back(at(0.5 * d + s * std::cos(ang), s * std::sin(ang), phi()));
      }
      if (k % 4 == 0)  // sectors 0 and 4: a filled plane
        for (int i = 0; i < 150; ++i)
          pts.push_back(at(3e-6 + 11e-6 * u(rng), 0.6e-6 + 8.4e-6 * u(rng), phi()));
    }
    const ConeGeometry g = measure_cone(pts, axis, top, 2.6e-6, r, 8);
    INFO("measured " << g.angle_deg << " +- " << g.angle_spread_deg << " deg, length " << g.length
                     << ", diameter " << g.surface_diameter);
    CHECK(g.sectors_used == 8);
    CHECK(g.angle_deg == Approx(30.0).epsilon(1e-9));
    CHECK(g.length == Approx(l).epsilon(1e-9));
    CHECK(g.surface_diameter == Approx(d).epsilon(0.02));
    CHECK(g.angle_spread_deg > 1.0);  // the crossed sectors still show in the spread
  }
  SECTION("one sector: spreads of one value are 0") {
    const auto pts = cone_points(axis, top, 30.0, d, l, 0.0, 0.0, 1, 1);
    const ConeGeometry g = measure_cone(pts, axis, top, 2.6e-6, r, 1);
    CHECK(g.sectors_used == 1);
    CHECK(g.angle_deg == Approx(30.0).epsilon(1e-9));
    CHECK(g.angle_spread_deg == 0.0);
    CHECK(g.length_spread == 0.0);
    CHECK(g.surface_diameter_spread == 0.0);
  }
  SECTION("exact points and one 5 nm off the flank: the round-off floor rejects it") {
    // The floor (1e-9 of the largest rho) keeps a noise-free fit from rejecting its own
    // round-off; it is far below a real displacement.
    auto pts = cone_points(axis, top, 30.0, d, l, 0.0, 0.0, 8, 1);
    const double ang = 30.0 * kPi / 180.0, s = 4e-6;
    pts.emplace_back(axis.x() + 0.5 * d + s * std::cos(ang), top - s * std::sin(ang) - 5e-9,
                     axis.z() + 1e-9);
    const ConeGeometry g = measure_cone(pts, axis, top, 2.6e-6, r, 8);
    CHECK(g.inliers == 8 * 35);
  }
  SECTION("the surface layer is one element diameter deep") {
    // One sector: 8 ring points at depth 0 and rho = d/2, and a 30 deg flank that meets the
    // surface 1 um further out, sampled every 0.1 um from 0.1 um below the layer (10 points
    // within a second diameter). Only the ring gives the surface diameter.
    const double ang = 30.0 * kPi / 180.0, rho0 = 0.5 * d + 1e-6;
    std::vector<Vec3> pts;
    for (int i = 0; i < 8; ++i) pts.emplace_back(axis.x() + 0.5 * d, top, axis.z());
    for (int i = 0; i < 60; ++i) {
      const double s = 1.2e-6 + 0.1e-6 * i;
      pts.emplace_back(axis.x() + rho0 + s * std::cos(ang), top - s * std::sin(ang), axis.z());
    }
    const ConeGeometry g = measure_cone(pts, axis, top, 0.0, r, 1);
    CHECK(g.angle_deg == Approx(30.0).epsilon(1e-9));
    CHECK(g.surface_diameter == Approx(d).epsilon(1e-9));
  }
  SECTION("points at azimuth 180 deg belong to the last sector") {
    // dz = 0 and dx < 0: atan2 gives +pi exactly, the upper end of the last sector.
    std::vector<Vec3> pts;
    const double ang = 30.0 * kPi / 180.0;
    for (int i = 0; i < 40; ++i) {
      const double s = l * i / 39.0;
      pts.emplace_back(axis.x() - (0.5 * d + s * std::cos(ang)), top - s * std::sin(ang), axis.z());
    }
    const ConeGeometry g = measure_cone(pts, axis, top, 2.6e-6, r, 8);
    CHECK(g.points_used == 40);
    CHECK(g.sectors_used == 1);
    CHECK(g.angle_deg == Approx(30.0).epsilon(1e-9));
  }
  // Hand-made (rho, depth) sets in the plane of azimuth 0 (one sector of 1) or in the planes
  // of azimuths -90 and +90 deg (sectors 0 and 1 of 2).
  const auto plane = [&](double rho, double depth, double phi) {
    return Vec3(axis.x() + rho * std::cos(phi), top - depth, axis.z() + rho * std::sin(phi));
  };
  const double ang = 30.0 * kPi / 180.0;
  SECTION("inliers: within 3 robust standard deviations (1.4826 x median |residual|)") {
    // 20 pairs at +-e about a 30 deg line (median |residual| e, limit 4.45 e), a pair at
    // +-4 e (kept) and a pair at +-5 e (rejected). The pairs leave the fitted line exact.
    const double e = 0.01e-6;
    std::vector<Vec3> pts;
    const auto on_line = [&](double rho) { return 1e-6 + (rho - 3e-6) * std::tan(ang); };
    for (int i = 0; i < 20; ++i) {
      const double rho = 3e-6 + 0.2e-6 * i;
      for (const double sgn : {1.0, -1.0}) {
        const double off = (i == 10 ? 4.0 : i == 12 ? 5.0 : 1.0) * e;
        pts.push_back(plane(rho, on_line(rho) + sgn * off, 0.0));
      }
    }
    const ConeGeometry g = measure_cone(pts, axis, top, 0.0, r, 1);
    CHECK(g.angle_deg == Approx(30.0).epsilon(1e-9));
    CHECK(g.inliers == 38);
  }
  SECTION("the crack runs on over gaps of up to four element diameters") {
    // Flank points every 0.2 um along a 30 deg flank from the surface, with a gap of 3.5
    // element diameters (1.75 um) between s = 3 um and s = 4.75 um, up to s = 8 um.
    std::vector<Vec3> pts;
    for (double s = 0.0; s <= 8.0001e-6; s += 0.2e-6) {
      if (s > 3.0001e-6 && s < 4.7499e-6) continue;
      pts.push_back(plane(0.5 * d + s * std::cos(ang), s * std::sin(ang), 0.0));
    }
    pts.push_back(plane(0.5 * d + 4.75e-6 * std::cos(ang), 4.75e-6 * std::sin(ang), 0.0));
    const ConeGeometry g = measure_cone(pts, axis, top, 0.0, r, 1);
    CHECK(g.angle_deg == Approx(30.0).epsilon(1e-9));
    CHECK(g.length == Approx(8e-6).epsilon(1e-6));
  }
  // Surface points (depth 0.2 um, within the surface layer) at rho = 5 um, carried up along
  // a flank of slope b to rho - 0.2 um / b.
  const auto flank = [&](std::vector<Vec3>& pts, double angle_deg, double phi) {
    const double a = angle_deg * kPi / 180.0;
    for (int i = 0; i < 20; ++i) {
      const double s = 1.2e-6 + 0.3e-6 * i;  // all below the surface layer (0.5 um)
      pts.push_back(plane(4e-6 + s * std::cos(a), s * std::sin(a), phi));
    }
  };
  const auto surface = [&](std::vector<Vec3>& pts, int count, double rho, double phi) {
    for (int i = 0; i < count; ++i) pts.push_back(plane(rho, 0.2e-6, phi));
  };
  // Sectors 0 (azimuth -90 deg) and 1 (+90 deg) of 2: a flank at the angle given (none for
  // 0), and `count` surface points at rho.
  const auto two_sectors = [&](double angle0, double angle1, int count0, double rho0, int count1,
                               double rho1) {
    std::vector<Vec3> pts;
    if (angle0 > 0.0) flank(pts, angle0, -0.5 * kPi);
    if (angle1 > 0.0) flank(pts, angle1, 0.5 * kPi);
    surface(pts, count0, rho0, -0.5 * kPi);
    surface(pts, count1, rho1, 0.5 * kPi);
    return measure_cone(pts, axis, top, 0.0, r, 2);
  };
  SECTION("surface diameter: a sector without a flank fit uses the median flank") {
    const ConeGeometry g = two_sectors(30.0, 0.0, 5, 5e-6, 5, 5e-6);
    CHECK(g.sectors_used == 1);
    CHECK(g.surface_diameter == Approx(2.0 * (5e-6 - 0.2e-6 / std::tan(ang))).epsilon(1e-9));
    CHECK(g.surface_diameter_spread < 1e-15);
  }
  SECTION("surface diameter: each sector carries its points along its own flank") {
    const ConeGeometry g = two_sectors(30.0, 40.0, 5, 5e-6, 5, 5e-6);
    CHECK(g.sectors_used == 2);
    CHECK(g.angle_deg == Approx(35.0).epsilon(1e-9));
    const double d30 = 2.0 * (5e-6 - 0.2e-6 / std::tan(ang));
    const double d40 = 2.0 * (5e-6 - 0.2e-6 / std::tan(40.0 * kPi / 180.0));
    CHECK(g.surface_diameter_spread == Approx((d40 - d30) / std::sqrt(2.0)).epsilon(1e-9));
  }
  SECTION("surface diameter spread: sectors of fewer than 3 surface points are left out") {
    const ConeGeometry g = two_sectors(30.0, 30.0, 5, 5e-6, 2, 6e-6);
    CHECK(g.surface_diameter_spread == 0.0);  // one sector's diameter
  }
  SECTION("too few points") {
    const ConeGeometry g = measure_cone({Vec3(1e-6, 0, 0)}, Vec3::Zero(), 0.0, 0.0, r, 8);
    CHECK(g.sectors_used == 0);
    CHECK(std::isnan(g.angle_deg));
    CHECK(std::isnan(g.length_spread));
    CHECK(std::isnan(g.surface_diameter_spread));
  }
}

TEST_CASE("indenter: bonded hcp block under the indenter follows P ~ delta^(3/2)", "[indenter]") {
  // A bonded hcp block with its bottom face held in y, indented slowly with local damping
  // through the whole time loop (Simulation::run with BoundaryStage + IndenterStage).
  // The block's beams are soft (E_mu = 0.7 GPa) against the indenter-element contact
  // (E* ~ 68 GPa): the approach is then that of the block, not of the element overlaps, and
  // continuum Hertz predicts P ∝ δ^{3/2} once a few elements touch.
  SampleSpec spec;
  spec.source = SampleSource::lattice;
  spec.lattice = LatticeKind::hcp;
  spec.shape.kind = ShapeKind::box;
  spec.shape.size = Vec3(16e-6, 14e-6, 16e-6);
  spec.spacing = 1e-6;
  spec.bonding = BondingKind::cutoff;
  spec.bond_cutoff = 1.05;
  const Sample sample = build_sample(spec);
  RunConfig c = test::basic_config(0.7e9, 0.5);
  c.integrator.damping = DampingKind::local;
  c.integrator.alpha = 0.6;
  c.integrator.safety = 0.2;
  c.indenter.enabled = true;
  c.indenter.radius = 30e-6;
  c.indenter.velocity = 0.25;
  c.stop.max_travel = 0.3e-6;
  c.stop.max_steps = 1000000;
  c.output.curve_every = 20;
  c.groups = {test::face_group("bottom", 1, -1, 0.6e-6, {false, true, false})};  // bottom layer
  Simulation sim = test::make_sim(sample, c);
  sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
  auto& ind =
      *static_cast<IndenterStage*>(sim.add_stage(std::make_unique<IndenterStage>(sim, c.indenter)));
  const auto cols = make_columns({"step", "indenter"}, sim);
  std::vector<std::vector<double>> rows;
  IndentationLog log;
  sim.on_output = [&](const Simulation& s) {
    std::vector<double> row;
    for (const auto& col : cols) row.push_back(col.value(s));
    rows.push_back(row);
    log.record(s);
  };
  const RunResult res = sim.run();
  INFO(sim.el.size() << " elements, " << sim.beams.size() << " beams, " << res.steps
                     << " steps, dt " << sim.dt << " s, " << res.wall_seconds << " s wall");
  // (Measured here: about 4300 elements, 23600 beams, 1650 steps; exponent 1.48, reaction
  // within 3 % of P. A thinner block stiffens as the contact grows: 1.56 at 10 um, 1.67 at
  // 6 um thickness, the finite-thickness effect of Hertz on a layer.)
  CHECK(res.stop_reason == "max_travel");
  CHECK(log.curve().step.size() == rows.size());
  for (const auto& row : rows)
    for (double v : row) REQUIRE(std::isfinite(v));
  const IndenterMeasures& m = ind.measures();
  CHECK(m.travel >= c.stop.max_travel);
  CHECK(m.force > 0.0);
  CHECK(m.contacts >= 20);
  CHECK(m.contacts == brute_force_contacts(sim, ind));
  CHECK(std::abs(m.force_on_sample.x()) < 0.02 * m.force);
  CHECK(std::abs(m.force_on_sample.z()) < 0.02 * m.force);
  // The bottom face carries the load (quasi-static: reaction ≈ P).
  const Group* g = sim.find_stage<BoundaryStage>()->find("bottom");
  double reaction = 0.0;
  for (Index i : g->members) reaction += sim.el.force[static_cast<std::size_t>(i)].y();
  INFO("reaction " << reaction << " N, P " << m.force << " N");
  CHECK(-reaction == Approx(m.force).epsilon(0.1));

  // Exponent of P(δ) by least squares in log-log, from 7 contacts on.
  double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
  for (const auto& row : rows) {
    const double delta = row[1], P = row[2], contacts = row[3];
    if (contacts < 7 || !(P > 0)) continue;
    const double x = std::log(delta), y = std::log(P);
    sx += x, sy += y, sxx += x * x, sxy += x * y, n += 1;
  }
  REQUIRE(n >= 10);
  const double exponent = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double prefactor = std::exp((sy - exponent * sx) / n);
  // Effective modulus of the block from P = 4/3 E* √R δ^{3/2} (diagnostic only).
  INFO("exponent " << exponent << " over " << n << " rows; block E* about "
                   << 0.75 * prefactor / std::sqrt(c.indenter.radius) << " Pa");
  CHECK(exponent == Approx(1.5).margin(0.15));

  // No crack in this elastic run: the figures say so.
  const auto figs = indentation_figures(sim, log);
  REQUIRE(!figs.empty());
  for (const auto& f : figs) {
    if (f.key == "peak_force_N") CHECK(f.value == Approx(ind.peak().force));
    if (f.key == "critical_load_start_N") CHECK(std::isnan(f.value));
    if (f.key == "hertz_band_rows") CHECK(f.value > 10);
  }
}

// scripts/plot_indentation's port of measure_cone (the cone of a Rankine run, from broken-beam
// midpoints, and validate_indentation's cross-check) must give the figures of
// core/measure/indentation.cpp. Noisy cones with outliers make every step of the rule count:
// the Theil–Sen start (subsampled with a stride above 1500 flank points in a sector), the
// two least-squares passes, each with its own inliers, the crack's end at a gap and the
// surface diameter. Two implementations written apart agree to round-off only when each
// step is the same.
TEST_CASE("indentation: the plotting script's cone fit gives the measure's figures", "[indenter]") {
  if (std::system("/usr/bin/python3 -c 'import numpy, yaml, matplotlib' 2>/dev/null") != 0) {
    WARN("numpy, yaml or matplotlib not available in /usr/bin/python3: port not compared");
    return;
  }
  const Vec3 axis(20e-6, 0.0, 20e-6);
  const double top = 20e-6, d = 13.5e-6, l = 8e-6, r = 0.25e-6, cr = 2.6e-6;
  const auto noisy_cone = [&](int sectors, int per_sector, double noise, double outliers,
                              std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> g(0.0, 1.0);
    const double ang = 30.0 * kPi / 180.0;
    std::vector<Vec3> pts;
    const auto at = [&](double rho, double depth, double phi) {
      return Vec3(axis.x() + rho * std::cos(phi), top - depth, axis.z() + rho * std::sin(phi));
    };
    for (int k = 0; k < sectors; ++k)
      for (int i = 0; i < per_sector; ++i) {
        const double phi = -kPi + 2.0 * kPi * (k + 0.05 + 0.9 * u(rng)) / sectors;
        const double s = l * u(rng);
        // Heavy tails: one point in five has five times the noise.
        const double e = noise * g(rng) * (u(rng) < 0.2 ? 5.0 : 1.0);
        pts.push_back(at(0.5 * d + s * std::cos(ang), s * std::sin(ang) + e, phi));
        if (u(rng) < outliers)
          pts.push_back(at(cr + 12e-6 * u(rng), 6e-6 * u(rng), -kPi + 2.0 * kPi * u(rng)));
      }
    return pts;
  };
  const std::string dir =
      (std::filesystem::temp_directory_path() / "granosim_test_cone_port").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const struct {
    int sectors, per_sector;
    double noise, outliers;
  } cases[] = {{8, 60, 0.04e-6, 0.3}, {2, 1700, 0.06e-6, 0.3}, {3, 2600, 0.05e-6, 0.4}};
  for (const auto& c : cases) {
    const auto pts = noisy_cone(c.sectors, c.per_sector, c.noise, c.outliers,
                                static_cast<std::uint64_t>(c.per_sector));
    const ConeGeometry g = measure_cone(pts, axis, top, cr, r, c.sectors);
    const std::string csv = dir + "/points.csv";
    {
      std::FILE* f = std::fopen(csv.c_str(), "w");
      REQUIRE(f != nullptr);
      for (const Vec3& p : pts) std::fprintf(f, "%.17g,%.17g,%.17g\n", p.x(), p.y(), p.z());
      REQUIRE(std::fclose(f) == 0);
    }
    char args[256];
    std::snprintf(args, sizeof args, " %.17g %.17g %.17g %.17g %.17g %d", axis.x(), axis.z(), top,
                  cr, r, c.sectors);
    const auto run =
        granosim::test::run_shell("/usr/bin/python3 " + std::string(GRANOSIM_SOURCE_DIR) +
                                  "/tests/python/cone_port.py " + csv + args);
    INFO(c.sectors << " sectors of " << c.per_sector << " flank points:\n" << run.output);
    REQUIRE(run.code == 0);
    const auto value = [&](const std::string& name) {
      const std::string key = name + " = ";
      const auto at = run.output.find(key);
      REQUIRE(at != std::string::npos);
      return std::stod(run.output.substr(at + key.size()));
    };
    CHECK(g.sectors_used == c.sectors);
    CHECK(value("sectors_used") == g.sectors_used);
    CHECK(value("points_used") == static_cast<double>(g.points_used));
    // Round-off only: polyfit and the closed-form least squares sum in different orders.
    CHECK(value("angle_deg") == Approx(g.angle_deg).epsilon(1e-9));
    CHECK(value("angle_spread_deg") == Approx(g.angle_spread_deg).epsilon(1e-6));
    CHECK(value("length") == Approx(g.length).epsilon(1e-9));
    CHECK(value("length_spread") == Approx(g.length_spread).epsilon(1e-6).margin(1e-15));
    CHECK(value("surface_diameter") == Approx(g.surface_diameter).epsilon(1e-9));
    CHECK(value("surface_diameter_spread") ==
          Approx(g.surface_diameter_spread).epsilon(1e-6).margin(1e-15));
    // The noisy fits are near the cone, so the comparison is of real fits.
    CHECK(g.angle_deg == Approx(30.0).margin(1.5));
  }
  std::filesystem::remove_all(dir);
}

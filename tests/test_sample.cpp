// Sample builders (DESIGN.md 3.1): lattices, lists, random close packing, bonding methods
// and the geometric criteria of the report.
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "core/integrate/simulation.hpp"
#include "core/sample/cell_grid.hpp"
#include "core/sample/sample.hpp"
#include "core/scene/assemble.hpp"
#include "core/state/error.hpp"

using namespace granosim;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

constexpr double kSpacing = 1e-6;  // m

SampleSpec box_spec(double x, double y, double z) {
  SampleSpec spec;
  spec.shape.kind = ShapeKind::box;
  spec.shape.size = Vec3(x, y, z);
  return spec;
}

SampleSpec cylinder_spec(double radius, double length) {
  SampleSpec spec;
  spec.shape.kind = ShapeKind::cylinder;
  spec.shape.radius = radius;
  spec.shape.length = length;
  return spec;
}

// Beams per element, each beam counted at both ends.
std::vector<int> degrees(const Sample& s) {
  std::vector<int> d(s.size(), 0);
  for (const auto& b : s.bonds) {
    ++d[static_cast<std::size_t>(b[0])];
    ++d[static_cast<std::size_t>(b[1])];
  }
  return d;
}

// Elements at least two spacings away from every face of the shape.
bool interior(const Sample& s, std::size_t i, double depth) {
  return s.shape.contains(s.position[i], depth);
}

bool all_inside(const Sample& s, double rel_tol) {
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!s.shape.contains(s.position[i], s.radius[i] * (1.0 - rel_tol))) return false;
  return true;
}

}  // namespace

TEST_CASE("shape volume, bounds and containment", "[sample]") {
  ShapeSpec box;
  box.size = Vec3(2.0, 3.0, 4.0);
  CHECK(box.volume() == Approx(24.0));
  CHECK(box.lower() == Vec3::Zero());
  CHECK(box.upper() == Vec3(2.0, 3.0, 4.0));
  CHECK(box.contains(Vec3(1.0, 1.0, 1.0), 0.5));
  CHECK_FALSE(box.contains(Vec3(1.0, 1.0, 1.0), 1.01));
  CHECK_FALSE(box.contains(Vec3(-0.1, 1.0, 1.0), 0.0));

  ShapeSpec cyl;
  cyl.kind = ShapeKind::cylinder;
  cyl.radius = 1.0;
  cyl.length = 5.0;
  CHECK(cyl.volume() == Approx(M_PI * 5.0));
  CHECK(cyl.lower() == Vec3(0.0, -1.0, -1.0));
  CHECK(cyl.upper() == Vec3(5.0, 1.0, 1.0));
  CHECK(cyl.contains(Vec3(2.5, 0.5, 0.5), 0.25));
  CHECK_FALSE(cyl.contains(Vec3(2.5, 0.6, 0.6), 0.25));
  CHECK_FALSE(cyl.contains(Vec3(0.1, 0.0, 0.0), 0.25));
}

TEST_CASE("simple cubic lattice fills a box with the right counts", "[sample]") {
  SampleSpec spec = box_spec(10 * kSpacing, 6 * kSpacing, 4.5 * kSpacing);
  spec.source = SampleSource::lattice;
  spec.lattice = LatticeKind::sc;
  spec.spacing = kSpacing;
  spec.bonding = BondingKind::cutoff;
  spec.bond_cutoff = 1.05;
  const Sample s = build_sample(spec);
  CHECK(s.size() == 10u * 6u * 4u);
  CHECK(all_inside(s, 1e-6));
  // Beams of an n1×n2×n3 grid: (n1−1)n2n3 + n1(n2−1)n3 + n1n2(n3−1).
  CHECK(s.bonds.size() == 9u * 6u * 4u + 10u * 5u * 4u + 10u * 6u * 3u);
  const auto d = degrees(s);
  int interior_count = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (interior(s, i, 1.2 * kSpacing)) {
      CHECK(d[i] == 6);
      ++interior_count;
    }
  CHECK(interior_count > 0);
  CHECK(s.report.cardinal_max == 6);
  CHECK(s.report.cardinal_min == 3);
  CHECK(s.report.radius_mean == Approx(0.5 * kSpacing));
  CHECK(s.report.volume_fraction == Approx(240 * M_PI / 6.0 / (10 * 6 * 4.5)));
  CHECK(s.report.fabric_deviator < 0.05);  // sc fabric is close to I/3
}

TEST_CASE("hcp lattice has 12 neighbours inside and spheres inside the shape", "[sample]") {
  for (ShapeKind kind : {ShapeKind::box, ShapeKind::cylinder}) {
    SampleSpec spec = kind == ShapeKind::box ? box_spec(9 * kSpacing, 8 * kSpacing, 7 * kSpacing)
                                             : cylinder_spec(4 * kSpacing, 10 * kSpacing);
    spec.source = SampleSource::lattice;
    spec.lattice = LatticeKind::hcp;
    spec.spacing = kSpacing;
    spec.bonding = BondingKind::cutoff;
    spec.bond_cutoff = 1.01;
    const Sample s = build_sample(spec);
    CHECK(all_inside(s, 1e-6));
    const auto d = degrees(s);
    int interior_count = 0;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (interior(s, i, 1.6 * kSpacing)) {
        CHECK(d[i] == 12);
        ++interior_count;
      }
    CHECK(interior_count > 10);
    CHECK(s.report.cardinal_max == 12);
    // hcp packs at π/(3√2) ≈ 0.74 in the bulk; the faces lower it.
    CHECK(s.report.volume_fraction > 0.45);
    CHECK(s.report.volume_fraction < 0.7405);
    CHECK(s.report.surface_fraction > 0.0);
    CHECK(s.report.surface_fraction < 1.0);
  }
}

TEST_CASE("hcp lattice count in a large box matches the density", "[sample]") {
  SampleSpec spec = box_spec(30 * kSpacing, 30 * kSpacing, 30 * kSpacing);
  spec.source = SampleSource::lattice;
  spec.lattice = LatticeKind::hcp;
  spec.spacing = kSpacing;
  const Sample s = build_lattice(spec);
  // √2 / a³ elements per unit volume, less a surface layer.
  const double bulk = std::sqrt(2.0) * 27000.0;
  CHECK(static_cast<double>(s.size()) < bulk);
  CHECK(static_cast<double>(s.size()) > 0.8 * bulk);
}

TEST_CASE("list sample keeps given beams and checks them", "[sample]") {
  SampleSpec spec;
  spec.source = SampleSource::list;
  spec.list_positions = {Vec3(0, 0, 0), Vec3(2e-6, 0, 0), Vec3(0, 2e-6, 0)};
  spec.list_radii = {1e-6, 1e-6, 1e-6};
  spec.list_beams = {{2, 0}, {0, 1}};
  const Sample s = build_sample(spec);
  REQUIRE(s.size() == 3u);
  REQUIRE(s.bonds.size() == 2u);
  for (const auto& b : s.bonds) CHECK(b[0] < b[1]);
  CHECK(s.report.cardinal_max == 2);
  CHECK(s.report.volume_fraction == 0.0);  // no shape given

  spec.list_beams = {{0, 1}, {1, 0}};
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.list.beams"));
  spec.list_beams = {{0, 3}};
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.list.beams"));
  spec.list_beams = {};
  spec.list_radii = {1e-6, 1e-6};
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.list.elements"));
  // Two elements at one place (a beam between them would have no direction).
  spec.list_positions = {Vec3(0, 0, 0), Vec3(2e-6, 0, 0), Vec3(2e-6, 0, 0)};
  spec.list_radii = {1e-6, 1e-6, 1e-6};
  spec.list_beams = {{0, 1}, {1, 2}};
  CHECK_THROWS_WITH(build_sample(spec),
                    Contains("sample.list.elements: elements 1 and 2 are at the same position"));
  spec.list_radii = {1e-6, -1e-6, 1e-6};
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.list.elements"));
}

// The report's radius and overlap figures on hand-made samples (closed forms).
TEST_CASE("sample report: radius spread and overlaps of hand-made samples", "[sample]") {
  Sample far;  // radii 1, 2, 3 um, far apart: population standard deviation sqrt(2/3) um
  far.position = {Vec3(0, 0, 0), Vec3(10e-6, 0, 0), Vec3(20e-6, 0, 0)};
  far.radius = {1e-6, 2e-6, 3e-6};
  compute_report(far);
  CHECK(far.report.radius_mean == Approx(2e-6));
  CHECK(far.report.radius_min == 1e-6);
  CHECK(far.report.radius_max == 3e-6);
  CHECK(far.report.radius_std == Approx(std::sqrt(2.0 / 3.0) * 1e-6).epsilon(1e-12));
  CHECK(far.report.max_overlap == 0.0);
  Sample row;  // r = 1 um at x = 0, 1.9, 3.7 um: overlaps 0.1 and 0.2 um
  row.position = {Vec3(0, 0, 0), Vec3(1.9e-6, 0, 0), Vec3(3.7e-6, 0, 0)};
  row.radius = {1e-6, 1e-6, 1e-6};
  compute_report(row);
  CHECK(row.report.max_overlap == Approx(0.2e-6).epsilon(1e-9));
  CHECK(row.report.mean_overlap == Approx(0.15e-6).epsilon(1e-9));
  CHECK(row.report.radius_std == 0.0);
}

// Degenerate triangulations still bond: two elements (one edge), three (a triangle); a
// non-positive hull factor is refused by name.
TEST_CASE("Delaunay bonding of two and three elements", "[sample]") {
  Sample s;
  s.position = {Vec3(0, 0, 0), Vec3(2e-6, 0, 0)};
  s.radius = {1e-6, 1e-6};
  bond_delaunay(s, 2.5);
  CHECK(s.bonds == std::vector<std::array<Index, 2>>{{0, 1}});
  s.position.push_back(Vec3(0, 2e-6, 0));
  s.radius.push_back(1e-6);
  bond_delaunay(s, 2.5);
  CHECK(s.bonds == std::vector<std::array<Index, 2>>{{0, 1}, {0, 2}, {1, 2}});
  CHECK_THROWS_WITH(bond_delaunay(s, 0.0), Contains("sample.hull_edge_factor"));
}

TEST_CASE("contact bonding: touching pairs within 0.5 % of r, rattlers to their nearest",
          "[sample]") {
  // Radii 1, so r̄ = 1. A touching chain 0-1-2; 3 at a gap of 0.004 from 2 (in contact);
  // 4 at 0.006 from 0 (no contact, and more than 0.5 from the others: a rattler, bonded to
  // its nearest, 0); 5 at 0.1 from 4 (a rattler, bonded to 4); 6 out of everyone's reach.
  Sample s;
  s.position = {Vec3(0, 0, 0),     Vec3(2, 0, 0),     Vec3(4, 0, 0),   Vec3(6.004, 0, 0),
                Vec3(0, 2.006, 0), Vec3(0, 4.106, 0), Vec3(50, 50, 50)};
  s.radius.assign(7, 1.0);
  bond_contacts(s, kContactTolerance);
  using B = std::array<Index, 2>;
  CHECK(s.bonds == std::vector<B>{{0, 1}, {0, 4}, {1, 2}, {2, 3}, {4, 5}});
  CHECK(std::is_sorted(s.bonds.begin(), s.bonds.end()));
  const auto deg = degrees(s);
  CHECK(deg[6] == 0);  // out of every element's reach
  // With a tolerance of 0.05 (the earlier value) 4 touches 0 directly: the same bond, and 5
  // stays a rattler bonded to 4.
  bond_contacts(s, 0.05);
  CHECK(s.bonds == std::vector<B>{{0, 1}, {0, 4}, {1, 2}, {2, 3}, {4, 5}});
  CHECK_THROWS_AS(bond_contacts(s, -1.0), UserError);
}

TEST_CASE("spatial sort remaps bonds and is deterministic", "[sample]") {
  SampleSpec spec = box_spec(8 * kSpacing, 8 * kSpacing, 8 * kSpacing);
  spec.spacing = kSpacing;
  Sample s = build_lattice(spec);
  bond_cutoff(s, 1.05);
  const std::size_t nb = s.bonds.size();
  // Lengths of the bonds as a multiset must survive the reordering.
  auto lengths = [](const Sample& t) {
    std::vector<double> l;
    for (const auto& b : t.bonds)
      l.push_back(
          (t.position[static_cast<std::size_t>(b[0])] - t.position[static_cast<std::size_t>(b[1])])
              .norm());
    std::sort(l.begin(), l.end());
    return l;
  };
  const auto before = lengths(s);
  sort_spatially(s);
  CHECK(s.bonds.size() == nb);
  CHECK(lengths(s) == before);
  CHECK(std::is_sorted(s.bonds.begin(), s.bonds.end()));
  for (const auto& b : s.bonds) CHECK(b[0] < b[1]);
  Sample again = s;
  sort_spatially(again);
  CHECK(again.position == s.position);
  CHECK(again.bonds == s.bonds);

  // Saved beam references follow their beams: still the chord from the first end to the
  // second (both ends' frames are the identity here) after ends trade places.
  Sample refd = build_lattice(spec);
  bond_cutoff(refd, 1.05);
  std::reverse(refd.position.begin(), refd.position.end());  // most bonds get i > j after the sort
  for (const auto& b : refd.bonds) {
    const Vec3 n = (refd.position[static_cast<std::size_t>(b[1])] -
                    refd.position[static_cast<std::size_t>(b[0])])
                       .normalized();
    const Vec3 p = n.unitOrthogonal();
    refd.beam_refs.push_back(BeamRef{1e-6, 1e-7, n, n, p, p});
  }
  sort_spatially(refd);
  bool stress_free = true;
  for (std::size_t k = 0; k < refd.bonds.size(); ++k) {
    const auto& b = refd.bonds[k];
    const Vec3 n = (refd.position[static_cast<std::size_t>(b[1])] -
                    refd.position[static_cast<std::size_t>(b[0])])
                       .normalized();
    const BeamRef& r = refd.beam_refs[k];
    stress_free = stress_free && (r.dir1 - n).norm() < 1e-12 && (r.dir2 - n).norm() < 1e-12 &&
                  r.perp1 == r.perp2 && std::abs(r.perp1.dot(n)) < 1e-12;
  }
  CHECK(stress_free);

  // Per-end data go with their end: an orientation and a perpendicular that are functions of
  // the element's position (all positions differ) are found at the new index of that element.
  const auto tag = [](const Vec3& p) { return Vec3(p + Vec3(1e-6, 2e-6, 3e-6)).normalized(); };
  Sample ends = build_lattice(spec);
  bond_cutoff(ends, 1.05);
  std::reverse(ends.position.begin(), ends.position.end());
  for (const Vec3& p : ends.position)
    ends.orientation.push_back(Quat(Eigen::AngleAxisd(1e5 * p.norm(), tag(p))));
  for (const auto& b : ends.bonds) {
    const Vec3 p1 = ends.position[static_cast<std::size_t>(b[0])];
    const Vec3 p2 = ends.position[static_cast<std::size_t>(b[1])];
    ends.beam_refs.push_back(BeamRef{1e-6, 1e-7, tag(p1), tag(p2), tag(p1), tag(p2)});
  }
  sort_spatially(ends);
  bool follow = true;
  for (std::size_t i = 0; i < ends.size(); ++i) {
    const Vec3& p = ends.position[i];
    follow = follow &&
             ends.orientation[i].isApprox(Quat(Eigen::AngleAxisd(1e5 * p.norm(), tag(p))), 1e-15);
  }
  for (std::size_t k = 0; k < ends.bonds.size(); ++k) {
    const Vec3 p1 = ends.position[static_cast<std::size_t>(ends.bonds[k][0])];
    const Vec3 p2 = ends.position[static_cast<std::size_t>(ends.bonds[k][1])];
    const BeamRef& r = ends.beam_refs[k];
    follow = follow && r.perp1 == tag(p1) && r.perp2 == tag(p2);
  }
  CHECK(follow);
}

TEST_CASE("bad lattice and shape parameters are user errors naming the key", "[sample]") {
  SampleSpec spec = box_spec(-1e-5, 2e-5, 3e-5);
  spec.spacing = kSpacing;
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.size") && Contains("positive") &&
                                            Contains("found [-1e-05, 2e-05, 3e-05]"));
  spec = cylinder_spec(0.0, 1e-5);
  spec.spacing = kSpacing;
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.radius"));
  for (const double length : {-1.0, 0.0}) {
    spec = cylinder_spec(1e-5, length);
    spec.spacing = kSpacing;
    CHECK_THROWS_WITH(build_sample(spec), Contains("sample.length") && Contains("positive"));
  }
  // The message gives the shape's smallest extent: the box's least edge, the cylinder's
  // diameter or length, whichever is smaller.
  spec = box_spec(3e-5, 1e-5, 2e-5);
  spec.spacing = 4e-5;
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.spacing") && Contains("no element") &&
                                            Contains("(smallest extent 1e-05 m)"));
  spec = cylinder_spec(0.4e-5, 3e-5);
  spec.spacing = 4e-5;
  CHECK_THROWS_WITH(build_sample(spec), Contains("(smallest extent 8e-06 m)"));
  spec = cylinder_spec(2e-5, 1.5e-5);
  spec.spacing = 5e-5;
  CHECK_THROWS_WITH(build_sample(spec), Contains("(smallest extent 1.5e-05 m)"));
  spec = box_spec(1e-5, 1e-5, 1e-5);
  spec.spacing = 2e-5;
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.spacing") && Contains("no element"));
  spec.spacing = 0.0;
  CHECK_THROWS_AS(build_sample(spec), UserError);
  spec.spacing = kSpacing;
  spec.bond_cutoff = -1.0;
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.bond_cutoff"));
  spec.bond_cutoff = 1.1;
  spec.source = SampleSource::file;
  CHECK_THROWS_AS(build_sample(spec), InternalError);
}

// ---- random close packing -------------------------------------------------------------

namespace {

SampleSpec random_spec(SampleSpec spec, std::int64_t elements, BondingKind bonding,
                       std::uint64_t seed = 1) {
  spec.source = SampleSource::random;
  spec.elements = elements;
  spec.bonding = bonding;
  spec.seed = seed;
  return spec;
}

// Built once per process: a ~3000-element cube and cylinder (contacts), and 10 000 elements
// (Delaunay) for the isotropy criteria.
const Sample& random_box() {
  static const Sample s =
      build_sample(random_spec(box_spec(20e-6, 20e-6, 20e-6), 3000, BondingKind::contacts));
  return s;
}
const Sample& random_cylinder() {
  static const Sample s =
      build_sample(random_spec(cylinder_spec(10e-6, 20e-6), 3000, BondingKind::contacts));
  return s;
}
const Sample& random_10k() {
  static const Sample s =
      build_sample(random_spec(box_spec(30e-6, 30e-6, 30e-6), 10000, BondingKind::delaunay));
  return s;
}

void check_packing(const Sample& s, std::int64_t elements, double max_mean_overlap) {
  const SampleReport& r = s.report;
  CHECK(r.elements == elements);
  CHECK(r.volume_fraction == Approx(0.63).margin(0.01));
  CHECK(r.radius_mean > 0.0);
  CHECK(r.radius_min >= 0.75 * r.radius_mean * 0.99);
  CHECK(r.radius_max <= 1.25 * r.radius_mean * 1.01);
  // Uniform law of half-width 0.25: standard deviation 0.25/√3 of the mean.
  CHECK(r.radius_std / r.radius_mean == Approx(0.25 / std::sqrt(3.0)).margin(0.01));
  CHECK(r.mean_overlap < max_mean_overlap * r.radius_mean);
  CHECK(all_inside(s, 1e-9));
}

}  // namespace

// Flat faces keep the spheres next to them from packing as densely as in the bulk: a cube of
// ~3000 elements jams near 0.61 (the deficit scales with N^(-1/3)), so at 0.63 − 0.01 its
// mean overlap stays near 1.2 % of r̄. The 0.5 % goal is checked where it is reachable: at a
// lower target for 3000 elements, and at 0.63 ± 0.01 for 10 000 (below) and more
// (scripts/bench_sample).
TEST_CASE("random packing of a box reaches the volume fraction, inside the shape", "[sample]") {
  check_packing(random_box(), 3000, 0.02);
}

TEST_CASE("random packing of a cylinder reaches the volume fraction, inside it", "[sample]") {
  check_packing(random_cylinder(), 3000, 0.02);
}

TEST_CASE("random packing below jamming has overlaps under 0.5 % of the mean radius", "[sample]") {
  for (ShapeKind kind : {ShapeKind::box, ShapeKind::cylinder}) {
    SampleSpec spec = random_spec(
        kind == ShapeKind::box ? box_spec(20e-6, 20e-6, 20e-6) : cylinder_spec(10e-6, 20e-6), 3000,
        BondingKind::contacts);
    spec.volume_fraction = 0.60;
    const Sample s = build_sample(spec);
    CHECK(s.report.volume_fraction == Approx(0.60).margin(0.01));
    CHECK(s.report.mean_overlap < 0.005 * s.report.radius_mean);
    CHECK(all_inside(s, 1e-9));
  }
}

TEST_CASE("random packing of 10 000 elements: fraction, overlap, cardinal, isotropy", "[sample]") {
  const Sample& s = random_10k();
  const SampleReport& r = s.report;
  CHECK(r.elements == 10000);
  CHECK(r.volume_fraction == Approx(0.63).margin(0.01));
  CHECK(r.mean_overlap < 0.005 * r.radius_mean);
  CHECK(all_inside(s, 1e-9));
  // Delaunay: ≈ 13 beams per element counted at both ends (paper section 3).
  CHECK(r.cardinal_mean > 11.5);
  CHECK(r.cardinal_mean < 14.5);
  CHECK(r.dropped_edges > 0);
  CHECK(r.fabric_deviator < 0.05);
  CHECK(r.fabric.trace() == Approx(1.0));
  // The contacts of the same packing are as isotropic (paper Fig. 3).
  Sample c = s;
  bond_contacts(c, kContactTolerance);
  compute_report(c);
  // Contacts of a random close packing: ≈ 6 (paper section 3; isostatic frictionless
  // spheres); no element without a beam.
  CHECK(c.report.cardinal_mean > 5.5);
  CHECK(c.report.cardinal_mean < 6.5);
  CHECK(c.report.cardinal_min >= 1);
  CHECK(c.report.fabric_deviator < 0.05);
  CHECK(c.report.dropped_edges == 0);
}

TEST_CASE("random packing of 10 000 elements: radius and direction histograms", "[sample]") {
  const Sample& s = random_10k();
  const SampleReport& r = s.report;
  // Radii: uniform on r̄(1 ± 0.25), so about 1000 elements in each of the 10 bins.
  REQUIRE(r.radius_histogram.size() == static_cast<std::size_t>(kRadiusBins));
  std::int64_t total = 0;
  for (std::int64_t k : r.radius_histogram) {
    total += k;
    CHECK(k > 850);  // binomial: 1000 ± 30 (one standard deviation)
    CHECK(k < 1150);
  }
  CHECK(total == r.elements);
  // Directions: every beam in one bin, the bins' densities near the isotropic 1.
  REQUIRE(r.direction_histogram.size() == static_cast<std::size_t>(kPolarBins * kAzimuthBins));
  std::int64_t beams = 0;
  for (std::int64_t k : r.direction_histogram) beams += k;
  CHECK(beams == r.beams);
  INFO("direction density " << r.direction_density_min << " .. " << r.direction_density_max);
  // Measured 0.864 .. 1.185: binomial noise (about 970 beams a bin, ±3 %) and the layering
  // along the box faces, whose beams lie in the faces' planes.
  CHECK(r.direction_density_min > 0.8);
  CHECK(r.direction_density_max < 1.25);
  // A sample of equal radii has one radius bin; a lattice's beams fill a few direction bins.
  SampleSpec spec = box_spec(6 * kSpacing, 6 * kSpacing, 6 * kSpacing);
  spec.spacing = kSpacing;
  Sample lat = build_lattice(spec);
  bond_cutoff(lat, 1.05);
  compute_report(lat);
  CHECK(lat.report.radius_histogram == std::vector<std::int64_t>{lat.report.elements});
  CHECK(lat.report.radius_std == 0.0);  // no round-off where all radii are equal
  const auto filled =
      std::count_if(lat.report.direction_histogram.begin(), lat.report.direction_histogram.end(),
                    [](std::int64_t k) { return k > 0; });
  CHECK(filled == 3);  // the sc lattice's x, y and z beams
  CHECK(lat.report.direction_density_min == 0.0);
  // 6 x 6 x 6 elements: 180 beams along each axis, 540 in 72 bins (7.5 a bin isotropic).
  CHECK(lat.report.direction_density_max == 24.0);
}

TEST_CASE("sample report: direction bins of hand-placed beams, folded and undirected", "[sample]") {
  // Bin = band x 12 + sector: band = floor(6 n_y) (n_y = 1 in band 5), sector =
  // floor(12 (atan2(n_z, n_x) + pi) / 2 pi). A beam and its reverse share a bin: the fold
  // to n_y >= 0 keeps n_z > 0 on the equator and n_x > 0 on the x axis.
  Sample s;
  const double h = std::sqrt(0.75);
  s.position = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(0, 0.5, -h)};
  s.radius.assign(5, 0.1);
  s.bonds = {{1, 0}, {0, 1}, {3, 0}, {2, 0}, {0, 2}, {4, 0}};
  compute_histograms(s);
  std::vector<std::int64_t> expected(static_cast<std::size_t>(kPolarBins * kAzimuthBins), 0);
  expected[6] = 2;   // -x and +x: n = +x, atan2(0, 1) = 0, sector 6
  expected[9] = 1;   // -z: n = +z, atan2(1, 0) = 90 deg, sector 9
  expected[66] = 2;  // -y and +y: n = +y, band 5, atan2(0, 0) = 0, sector 6 (both)
  expected[39] = 1;  // (0, -0.5, 0.866): n = (0, 0.5, -0.866), band 3, atan2 -90 deg, sector 3
  CHECK(s.report.direction_histogram == expected);
  // 6 beams over 72 bins: 1/12 a bin isotropic; the fullest bins hold 2.
  CHECK(s.report.direction_density_max == 24.0);
  CHECK(s.report.direction_density_min == 0.0);
}

TEST_CASE("sample report: surface elements are those within one mean diameter of the boundary",
          "[sample]") {
  // A 10 x 10 x 10 box, radii 1: the margin is 2. A centre at 2 or 8 from a face is inside
  // (the boundary counts as inside); at 1.5 or 9 it is a surface element.
  Sample s;
  s.shape.kind = ShapeKind::box;
  s.shape.size = Vec3(10, 10, 10);
  s.position = {Vec3(5, 5, 5), Vec3(2, 5, 5), Vec3(1.5, 5, 5), Vec3(5, 5, 9), Vec3(5, 8, 5)};
  s.radius.assign(5, 1.0);
  compute_report(s);
  CHECK(s.report.surface_fraction == 0.4);
  // A cylinder of radius 6 (axis x, length 10): inside within 4 of the axis.
  s.shape.kind = ShapeKind::cylinder;
  s.shape.radius = 6.0;
  s.shape.length = 10.0;
  s.position = {Vec3(5, 0, 0), Vec3(5, 4, 0), Vec3(5, 3, 3), Vec3(5, 0, -4.5), Vec3(1, 0, 0)};
  compute_report(s);
  CHECK(s.report.surface_fraction == 0.6);  // (5, 3, 3) is 4.24 off the axis; x = 1 < 2
}

TEST_CASE("random packing of 10 000 elements: spatial order of the elements", "[sample]") {
  // Sorted along a Morton curve: consecutive elements are near each other in space and the
  // two ends of a beam near each other in memory. Measured: a mean step of 2.9 r̄ between
  // consecutive elements (27 r̄ in a random order) and a mean beam span of 280 elements of
  // 10 000 (a random order: a third of the array); the curve's jumps between its large cells
  // make the span's mean.
  const Sample& s = random_10k();
  const std::size_t n = s.size();
  const auto mean_step = [&](const std::vector<std::size_t>& order) {
    double sum = 0.0;
    for (std::size_t k = 1; k < n; ++k)
      sum += (s.position[order[k]] - s.position[order[k - 1]]).norm();
    return sum / static_cast<double>(n - 1);
  };
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  const double sorted_step = mean_step(order);
  std::mt19937_64 g(3);
  std::shuffle(order.begin(), order.end(), g);
  const double shuffled_step = mean_step(order);
  double span = 0.0;
  for (const auto& b : s.bonds) span += static_cast<double>(b[1] - b[0]);
  span /= static_cast<double>(s.bonds.size());
  INFO("mean step " << sorted_step / s.report.radius_mean << " r (shuffled "
                    << shuffled_step / s.report.radius_mean << " r), mean beam span " << span);
  CHECK(sorted_step < 4.0 * s.report.radius_mean);
  CHECK(shuffled_step > 5.0 * sorted_step);
  CHECK(span < 0.05 * static_cast<double>(n));
}

TEST_CASE("random Delaunay sample starts stress-free: no force or torque at step 0", "[sample]") {
  // The assembled sample with the calibrated silica beams: every beam's reference is its
  // initial chord, so the first force evaluation gives zero loads up to round-off (the
  // kernel's chord length against the reference's, a few ulp: a strain of 1e-15).
  const Sample& s = random_10k();
  MaterialSpec mat;
  mat.density = 2200.0;
  BeamSpec beam;
  beam.young_modulus = 72.5e9;
  beam.poisson_ratio = 0.17;
  beam.radius_ratio = 0.5;
  State st = assemble(s, mat, beam);
  RunConfig c;
  c.material = mat;
  c.beam = beam;
  Simulation sim(std::move(st.elements), std::move(st.beams), c);
  sim.compute_forces();
  const double r = beam.radius_ratio * s.report.radius_mean;
  const double axial = beam.young_modulus * std::numbers::pi * r * r;  // EA, N
  double f_max = 0.0, t_max = 0.0;
  for (std::size_t i = 0; i < sim.el.size(); ++i) {
    f_max = std::max(f_max, sim.el.force[i].norm());
    t_max = std::max(t_max, sim.el.torque[i].norm());
  }
  INFO("max |f| " << f_max << " N, max |T| " << t_max << " N m, EA " << axial << " N");
  CHECK(f_max < 1e-12 * axial);
  CHECK(t_max < 1e-12 * axial * s.report.radius_mean);
}

TEST_CASE("contact and Delaunay cardinal numbers of a 3000-element packing", "[sample]") {
  const Sample& s = random_box();
  CHECK(s.report.cardinal_mean > 5.0);
  CHECK(s.report.cardinal_mean < 7.5);
  Sample d = s;
  bond_delaunay(d, 1.5);
  compute_report(d);
  CHECK(d.report.cardinal_mean > 11.5);
  CHECK(d.report.cardinal_mean < 14.5);
  CHECK(d.report.dropped_edges > 0);
  for (const auto& b : d.bonds) {
    REQUIRE(b[0] < b[1]);
    const auto i = static_cast<std::size_t>(b[0]), j = static_cast<std::size_t>(b[1]);
    REQUIRE((d.position[i] - d.position[j]).norm() <= 1.5 * (d.radius[i] + d.radius[j]));
  }
  CHECK(std::is_sorted(d.bonds.begin(), d.bonds.end()));
  // Beam directions are unit vectors, one per beam.
  const auto dirs = beam_directions(d);
  REQUIRE(dirs.size() == d.bonds.size());
  for (const Vec3& n : dirs) REQUIRE(n.norm() == Approx(1.0));
}

TEST_CASE("random packing is reproducible from the seed, whatever the thread count", "[sample]") {
  // Large enough for the packing to run threaded (more than 8 blocks of 1024 elements); a low
  // target keeps it quick.
  SampleSpec spec = random_spec(box_spec(30e-6, 20e-6, 30e-6), 9000, BondingKind::contacts);
  spec.volume_fraction = 0.55;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Sample one = build_sample(spec);
  omp_set_num_threads(2);
  const Sample two = build_sample(spec);
  omp_set_num_threads(threads);
  // Bit for bit.
  CHECK(one.position == two.position);
  CHECK(one.radius == two.radius);
  CHECK(one.bonds == two.bonds);

  // The same seed again (the shared 3000-element box), and other seeds.
  const Sample again =
      build_sample(random_spec(box_spec(20e-6, 20e-6, 20e-6), 3000, BondingKind::contacts));
  CHECK(again.position == random_box().position);
  CHECK(again.radius == random_box().radius);
  SampleSpec other = spec;
  other.elements = 500;  // small: only the difference matters
  other.seed = 2;
  const Sample b = build_sample(other);
  other.seed = 3;
  const Sample c = build_sample(other);
  CHECK(b.position != c.position);
  CHECK(b.radius != c.radius);
}

TEST_CASE("random packing with a mean radius instead of an element count", "[sample]") {
  SampleSpec spec = box_spec(12e-6, 12e-6, 12e-6);
  spec.source = SampleSource::random;
  spec.mean_radius = 0.6e-6;
  spec.bonding = BondingKind::contacts;
  const Sample s = build_sample(spec);
  // N = φ V / (4/3 π r̄³ (1 + δ²)).
  const double expected = 0.63 * 1728.0 / (4.0 / 3.0 * M_PI * 0.216 * 1.0625);
  CHECK(static_cast<double>(s.size()) == Approx(expected).margin(1.0));
  CHECK(s.report.radius_mean == Approx(0.6e-6).epsilon(0.02));
  CHECK(s.report.volume_fraction == Approx(0.63).margin(0.01));
}

TEST_CASE("impossible random packings are user errors naming the key", "[sample]") {
  SampleSpec spec = random_spec(box_spec(20e-6, 20e-6, 20e-6), 3, BondingKind::contacts);
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.elements") && Contains("too few"));
  spec.elements = 3000;
  spec.volume_fraction = 0.9;
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.volume_fraction") && Contains("0.9"));
  spec.volume_fraction = 0.63;
  spec.shape.size = Vec3(-1e-5, 2e-5, 2e-5);
  CHECK_THROWS_WITH(build_sample(spec),
                    Contains("sample.size: box edge lengths must be positive, found [-1e-05"));
  spec = random_spec(cylinder_spec(-1e-6, 2e-5), 3000, BondingKind::contacts);
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.radius"));
  // Positive sizes whose volume leaves double precision (it underflowed to 0, the mean radius
  // was 0 and the packing never ended; or it overflows): refused with the key of the size.
  spec = random_spec(cylinder_spec(1e-300, 2e-5), 3000, BondingKind::contacts);
  CHECK_THROWS_WITH(build_sample(spec),
                    StartsWith("sample.radius: the cylinder's volume, 0 m^3, is out of the range"));
  spec = random_spec(cylinder_spec(1e-5, 1e-300), 3000, BondingKind::contacts);
  CHECK_THROWS_WITH(build_sample(spec), StartsWith("sample.length: the cylinder's volume"));
  spec = random_spec(box_spec(1e-120, 1e-120, 1e-120), 3000, BondingKind::contacts);
  CHECK_THROWS_WITH(build_sample(spec), StartsWith("sample.size: the box's volume, 0 m^3"));
  spec = random_spec(box_spec(1e110, 1e110, 1e110), 3000, BondingKind::contacts);
  CHECK_THROWS_WITH(build_sample(spec), StartsWith("sample.size: the box's volume, inf m^3"));
  // The smallest normal volume is accepted (the check is on the volume, not on a length).
  CHECK_NOTHROW(validate_shape(box_spec(1e-100, 1e-100, 1e-100).shape));
  CHECK_THROWS(validate_shape(box_spec(1e-103, 1e-103, 1e-103).shape));
  spec = random_spec(box_spec(20e-6, 20e-6, 20e-6), 0, BondingKind::contacts);
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.elements"));
  spec.mean_radius = 30e-6;  // larger than the box
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.mean_radius"));
  spec.elements = 100;
  spec.mean_radius = 1e-6;
  CHECK_THROWS_WITH(build_sample(spec), Contains("not both"));
  spec = random_spec(box_spec(20e-6, 20e-6, 20e-6), 3000, BondingKind::delaunay);
  spec.hull_edge_factor = 0.0;
  CHECK_THROWS_WITH(build_sample(spec), Contains("sample.hull_edge_factor"));
}

// ---- benchmark (hidden; scripts/bench_sample runs it) -----------------------------------

namespace {

// Peak resident memory of this process so far (VmHWM), MB. Cumulative over the process.
double peak_memory_mb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return 0.0;
}

struct Timed {
  Sample sample;
  double seconds = 0.0;      // wall clock
  double cpu_seconds = 0.0;  // this process, all threads
};

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

Timed timed_build(const SampleSpec& spec) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_seconds();
  Timed t;
  t.sample = build_sample(spec);
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t.cpu_seconds = cpu_seconds() - c0;
  return t;
}

void print_report(const char* what, const SampleReport& r) {
  std::printf(
      "  %s: %lld elements, %lld beams, volume fraction %.4f, cardinal %.3f [%lld, %lld], "
      "fabric deviator %.4f, mean overlap %.3f %% r (max %.2f %%), dropped edges %lld, "
      "surface fraction %.3f\n",
      what, static_cast<long long>(r.elements), static_cast<long long>(r.beams), r.volume_fraction,
      r.cardinal_mean, static_cast<long long>(r.cardinal_min),
      static_cast<long long>(r.cardinal_max), r.fabric_deviator,
      100.0 * r.mean_overlap / r.radius_mean, 100.0 * r.max_overlap / r.radius_mean,
      static_cast<long long>(r.dropped_edges), r.surface_fraction);
  std::fflush(stdout);
}

}  // namespace

// Box 40 × 20 × 40 µm (the paper's sample size), Delaunay bonding, seed 1, target 0.63.
TEST_CASE("bench: sample builds of 10k, 80k and 320k elements", "[.bench_sample]") {
  SampleSpec spec = random_spec(box_spec(40e-6, 20e-6, 40e-6), 0, BondingKind::delaunay);
  double load[3] = {0.0, 0.0, 0.0};
  if (getloadavg(load, 3) != 3) load[0] = load[1] = load[2] = -1.0;
  std::printf(
      "bench_sample: %d OpenMP threads, %d cores, load average %.2f %.2f %.2f; box 40 x 20 x "
      "40 um, delaunay, seed 1\n",
      omp_get_max_threads(), omp_get_num_procs(), load[0], load[1], load[2]);
  if (load[0] > omp_get_num_procs() + 0.5)
    std::printf("  (oversubscribed machine: the packing runs on one thread, timings are high)\n");
  std::fflush(stdout);
  auto median_build = [&](std::int64_t n, int runs, Sample& kept) {
    spec.elements = n;
    std::vector<double> times;
    for (int k = 0; k < runs; ++k) {
      Timed t = timed_build(spec);
      std::printf("  %lld elements, run %d: %.2f s (CPU %.2f s)\n", static_cast<long long>(n),
                  k + 1, t.seconds, t.cpu_seconds);
      std::fflush(stdout);
      times.push_back(t.seconds);
      if (k + 1 == runs) kept = std::move(t.sample);
    }
    std::sort(times.begin(), times.end());
    return times[times.size() / 2];
  };
  Sample s10, s80, s320;
  const double t10 = median_build(10000, 3, s10);
  print_report("10k", s10.report);
  const double t80 = median_build(80000, 3, s80);
  print_report("80k delaunay", s80.report);
  const double memory80 = peak_memory_mb();
  std::printf("  peak memory after the 80k builds: %.0f MB\n", memory80);
  Sample contacts = s80;
  bond_contacts(contacts, kContactTolerance);
  compute_report(contacts);
  print_report("80k contacts", contacts.report);
  const double t320 = median_build(320000, 1, s320);
  print_report("320k", s320.report);
  std::printf("  peak memory after the 320k build: %.0f MB\n", peak_memory_mb());

  // Growth of the cost from 80 000 to 320 000 elements against N log N (4 x 12.68 / 11.29 =
  // 4.49) and N^2 (16); "no faster than N log N" is judged with 20 % for the machine's drift.
  const double growth = t320 / t80;
  const double nlogn = 4.0 * std::log(320000.0) / std::log(80000.0);
  std::printf(
      "criteria (80k): volume fraction 0.63 +- 0.01: %s; mean overlap < 0.5 %% r: %s; "
      "build < 30 s: %s; peak memory < 1 GB: %s\n",
      std::abs(s80.report.volume_fraction - 0.63) <= 0.01 ? "yes" : "NO",
      s80.report.mean_overlap < 0.005 * s80.report.radius_mean ? "yes" : "NO",
      t80 < 30.0 ? "yes" : "NO", memory80 < 1024.0 ? "yes" : "NO");
  std::printf(
      "cost growth 80k -> 320k: x %.2f (N log N: x %.2f, N^2: x 16): no faster than "
      "N log N: %s\n",
      growth, nlogn, growth <= 1.2 * nlogn ? "yes" : "NO");
  std::printf("figure sample_10k_s = %.2f s\n", t10);
  std::printf("figure sample_80k_s = %.2f s\n", t80);
  std::printf("figure sample_320k_s = %.2f s\n", t320);
  std::printf("figure sample_80k_peak_memory = %.0f MB\n", memory80);
  std::printf("figure sample_growth_80k_320k = %.2f\n", growth);
  std::printf("figure cardinal_delaunay = %.3f\n", s80.report.cardinal_mean);
  std::printf("figure cardinal_contacts = %.3f\n", contacts.report.cardinal_mean);
  std::printf("figure volume_fraction = %.4f\n", s80.report.volume_fraction);
  std::printf("figure fabric_deviator = %.4f\n", s80.report.fabric_deviator);
  std::fflush(stdout);
  CHECK(s80.report.elements == 80000);
}

TEST_CASE("sample: the geometric criteria name what a packing misses", "[sample]") {
  SampleReport r;
  r.radius_mean = 1e-6;
  r.volume_fraction = 0.625;
  r.mean_overlap = 0.004e-6;  // 0.4 % of r̄
  CHECK(criteria_misses(r, 0.63).empty());
  r.mean_overlap = 0.013e-6;  // 1.3 %: a jammed small cube
  auto m = criteria_misses(r, 0.63);
  REQUIRE(m.size() == 1);
  CHECK(m[0].find("mean overlap 1.30 %") != std::string::npos);
  r.volume_fraction = 0.615;  // 0.015 below the target
  m = criteria_misses(r, 0.63);
  REQUIRE(m.size() == 2);
  CHECK(m[0] == "volume fraction 0.6150 is not within 0.01 of the target 0.6300");
  CHECK(m[1].find("mean overlap 1.30 % of the mean radius is above 0.5 %") == 0);
  // "Within" includes the tolerance itself (a difference of exactly 0.01: target 0, 0.01).
  r.mean_overlap = 0.0;
  r.volume_fraction = kFractionTolerance;
  CHECK(criteria_misses(r, 0.0).empty());
  r.volume_fraction = std::nextafter(kFractionTolerance, 1.0);
  CHECK(criteria_misses(r, 0.0).size() == 1);
  // Elements without a beam (histogram bin 0) are named; none, or only bonded ones, are not.
  r.volume_fraction = 0.0;
  r.elements = 1200;
  r.cardinal_histogram = {0, 5, 1195};
  CHECK(criteria_misses(r, 0.0).empty());
  r.cardinal_histogram = {806, 0, 394};
  m = criteria_misses(r, 0.0);
  REQUIRE(m.size() == 1);
  CHECK(m[0] == "806 of 1200 elements have no beam (not part of the bonded solid)");
}

TEST_CASE("sample: a sample beyond this machine's memory is refused with the sizes in GB",
          "[sample]") {
  const double have =
      static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGE_SIZE));
  REQUIRE(have > 0.0);
  // 1 kB (1024 B) an element at the least: 1e15 elements need 1.024e18 B = 1.02e9 GB.
  std::ostringstream expected;
  expected.precision(3);
  expected << "sample.elements: 1e+15 elements need at least 1.02e+09 GB of memory (1 kB each at "
              "the least), this machine has "
           << have / 1e9 << " GB";
  CHECK_THROWS_WITH(detail::check_memory_for(1e15, "sample.elements"), expected.str());
  CHECK_NOTHROW(detail::check_memory_for(1000.0, "sample.elements"));
}

// ---- audit: random packing, contact bonding, lattices, pair search, spatial order ----------

namespace {

// Brute-force overlaps of touching pairs (any order, O(N^2)): mean and largest, m.
std::pair<double, double> brute_overlaps(const Sample& s) {
  double sum = 0.0, worst = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      const double o = s.radius[i] + s.radius[j] - (s.position[i] - s.position[j]).norm();
      if (o <= 0.0) continue;
      sum += o;
      ++count;
      worst = std::max(worst, o);
    }
  return {count > 0 ? sum / static_cast<double>(count) : 0.0, worst};
}

double sphere_volume_sum(const Sample& s) {
  double v = 0.0;
  for (double r : s.radius) v += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  return v;
}

}  // namespace

// Below jamming nothing needs to shrink: the radii are the seeded law r̄(1 ± δ) (the seed's
// std::mt19937_64, top 53 bits to [0, 1), one draw a radius), rescaled once so that they fill
// exactly the target fraction; the overlaps end below the last stage's 0.4 % of r̄ and every
// sphere is inside the shape with no tolerance (the final clamp in metres).
TEST_CASE("random packing below jamming keeps the seeded radius law and the exact fraction",
          "[sample]") {
  for (ShapeKind kind : {ShapeKind::box, ShapeKind::cylinder}) {
    SampleSpec spec = random_spec(
        kind == ShapeKind::box ? box_spec(10e-6, 8e-6, 9e-6) : cylinder_spec(5e-6, 9e-6), 400,
        BondingKind::contacts, 7);
    spec.volume_fraction = 0.5;
    const Sample s = build_random(spec);
    REQUIRE(s.size() == 400u);
    CHECK(sphere_volume_sum(s) / spec.shape.volume() == Approx(0.5).epsilon(1e-12));
    std::mt19937_64 g(7);
    std::vector<double> law(400);
    for (double& r : law) r = 1.0 + 0.25 * (2.0 * static_cast<double>(g() >> 11) * 0x1.0p-53 - 1.0);
    std::vector<double> radii = s.radius;
    std::sort(law.begin(), law.end());
    std::sort(radii.begin(), radii.end());
    const double unit = radii[0] / law[0];
    bool same_law = true;
    for (std::size_t k = 0; k < law.size(); ++k)
      same_law = same_law && std::abs(radii[k] / law[k] / unit - 1.0) < 1e-12;
    CHECK(same_law);
    // The packing's own goal is 0.4 % of the planned r̄ (its length unit), reached by the
    // hard-faced polish, after which nothing moves but for round-off.
    const auto [mean, worst] = brute_overlaps(s);
    const double rbar = detail::plan_random(spec).mean_radius;
    INFO("mean overlap " << mean / rbar << " r, largest " << worst / rbar << " r");
    CHECK(mean < 0.004 * rbar * (1.0 + 1e-9));
    CHECK(worst < 0.05 * rbar);
    // Inside with no tolerance along the box's axes and the cylinder's (the clamp in metres);
    // the curved face to round-off.
    bool inside = true;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Vec3& p = s.position[i];
      const double r = s.radius[i];
      if (kind == ShapeKind::box) {
        inside = inside && s.shape.contains(p, r);
      } else {
        inside = inside && p.x() >= r && p.x() <= spec.shape.length - r &&
                 s.shape.contains(p, r * (1.0 - 1e-14));
      }
    }
    CHECK(inside);
  }
}

// Jammed (400 spheres in a 10 um cube at 0.63: its faces lower the attainable fraction): the
// radii shrink, but by no more than 0.0095 in volume fraction.
TEST_CASE("random packing of a jammed small cube shrinks by at most 0.0095 in fraction",
          "[sample]") {
  const SampleSpec spec = random_spec(box_spec(10e-6, 10e-6, 10e-6), 400, BondingKind::contacts, 3);
  const Sample s = build_random(spec);
  const double phi = sphere_volume_sum(s) / spec.shape.volume();
  INFO("fraction " << phi);
  CHECK(phi >= 0.63 - 0.0095 - 1e-12);
  CHECK(phi <= 0.63 + 1e-12);
}

TEST_CASE("random packing plan: the bounds of its parameters and closed forms", "[sample]") {
  const double pi = std::numbers::pi;
  SampleSpec spec = random_spec(box_spec(20e-6, 20e-6, 20e-6), 3000, BondingKind::contacts);
  // Elements given: r̄ = ∛(φ V / (N · 4/3 π (1 + δ²))).
  auto plan = detail::plan_random(spec);
  CHECK(plan.count == 3000u);
  CHECK(plan.mean_radius ==
        Approx(std::cbrt(0.63 * 8e-15 / (3000.0 * 4.0 / 3.0 * pi * 1.0625))).epsilon(1e-12));
  // The largest fraction accepted is 0.66 itself; a fraction of 0 is the fraction's error.
  spec.volume_fraction = 0.66;
  CHECK_NOTHROW(check_sample_spec(spec));
  spec.volume_fraction = 0.0;
  CHECK_THROWS_WITH(detail::plan_random(spec),
                    Contains("sample.volume_fraction: 0 is out of reach"));
  spec.volume_fraction = 0.63;
  // Dispersion in [0, 1): 0 is equal radii, 4/3 π r̄³ each.
  spec.radius_dispersion = 1.0;
  CHECK_THROWS_WITH(detail::plan_random(spec),
                    Contains("sample.radius_dispersion: must be in [0, 1)"));
  spec.radius_dispersion = 0.0;
  plan = detail::plan_random(spec);
  CHECK(plan.mean_radius ==
        Approx(std::cbrt(0.63 * 8e-15 / (3000.0 * 4.0 / 3.0 * pi))).epsilon(1e-12));
  spec.radius_dispersion = 0.25;
  spec.elements = -5;
  CHECK_THROWS_WITH(detail::plan_random(spec),
                    Contains("sample.elements: a random sample needs a positive sample.elements"));
  // Mean radius given: N = round(φ V / (4/3 π r̄³ (1 + δ²))); 0.63 · 8000 / (4/3 π 1.0625) =
  // 1132.2 at r̄ = 1 um, and 0.5 · 8000 / (4/3 π 1.0625) = 898.7 (rounds up).
  spec.elements = 0;
  spec.mean_radius = 1e-6;
  CHECK(detail::plan_random(spec).count == 1132u);
  spec.volume_fraction = 0.5;
  CHECK(detail::plan_random(spec).count == 899u);
  // Two of the largest spheres across the smallest extent: r̄ ≤ extent / (4 (1 + δ)), equality
  // included (20 um / 5 = 4 um); the message asks for ⌈φ V / (4/3 π (extent / 5)³ · 1.0625)⌉ =
  // ⌈17.69⌉ = 18 elements.
  spec.volume_fraction = 0.63;
  spec.mean_radius = 20e-6 / (4.0 * 1.25);
  CHECK(detail::plan_random(spec).count == 18u);
  spec.mean_radius = 0.0;
  spec.elements = 8;  // r̄ = 5.2 um > 4 um
  CHECK_THROWS_WITH(detail::plan_random(spec), Contains("sample.elements: too few elements (8") &&
                                                   Contains("use at least 18 elements"));
  // At least 8 elements: 8 at φ = 0.2 fit (r̄ = 3.56 um), 7 do not.
  spec.volume_fraction = 0.2;
  CHECK(detail::plan_random(spec).count == 8u);
  spec.elements = 7;
  CHECK_THROWS_WITH(detail::plan_random(spec), Contains("too few elements (7"));
  // 2e8 elements are supported (this machine's memory may still refuse them).
  spec = random_spec(box_spec(1.0, 1.0, 1.0), 200000000, BondingKind::contacts);
  try {
    detail::plan_random(spec);
  } catch (const UserError& e) {
    CHECK_THAT(e.what(), !Contains("supported") || Contains("of memory"));
  }
}

TEST_CASE("contact bonding: exact gaps at the tolerance and ties to the first pair", "[sample]") {
  // Four unit spheres on a square of side 2.25: every edge a gap of exactly 0.25 (binary
  // exact). With a tolerance of 0.25 r̄ no pair is in contact (gap < tolerance is strict): all
  // four are rattlers, each bonded to its first nearest pair in (i, j) order.
  Sample s;
  s.position = {Vec3(0, 0, 0), Vec3(2.25, 0, 0), Vec3(0, 2.25, 0), Vec3(2.25, 2.25, 0)};
  s.radius.assign(4, 1.0);
  using B = std::array<Index, 2>;
  bond_contacts(s, 0.25);
  CHECK(s.bonds == std::vector<B>{{0, 1}, {0, 2}, {1, 3}});
  // A hair above the gap all four edges touch.
  bond_contacts(s, std::nextafter(0.25, 1.0));
  CHECK(s.bonds == std::vector<B>{{0, 1}, {0, 2}, {1, 3}, {2, 3}});
  // A tolerance of 0 is valid (nothing touches: rattlers only); an infinite one is not.
  CHECK_NOTHROW(bond_contacts(s, 0.0));
  CHECK(s.bonds == std::vector<B>{{0, 1}, {0, 2}, {1, 3}});
  CHECK_THROWS_AS(bond_contacts(s, std::numeric_limits<double>::infinity()), UserError);
}

TEST_CASE("contact bonding: gaps and reach in units of the mean radius and one bond a pair",
          "[sample]") {
  // Radii 2 (r̄ = 2): the tolerance 0.005 r̄ is a gap of 0.01, the rattlers' reach 0.5 r̄ = 1.
  // 0-1 at a gap of 0.008 touch; 2 is 0.9 from 1 (a rattler within reach); 3-4 touch (gap 0)
  // and 3 is 0.03 from 0 (0.015 r̄: no contact, and both are bonded already); 5 and 6 are
  // rattlers nearest each other (one bond); 7 is out of everyone's reach.
  Sample s;
  const double c = 4.03 / std::sqrt(2.0);
  s.position = {Vec3(0, 0, 0),       Vec3(-4.008, 0, 0), Vec3(-8.908, 0, 0), Vec3(c, c, 0),
                Vec3(c + 4.0, c, 0), Vec3(0, 0, 40),     Vec3(4.1, 0, 40),   Vec3(0, 0, -40)};
  s.radius.assign(8, 2.0);
  s.report.dropped_edges = 5;
  s.beam_refs.resize(3);
  bond_contacts(s, kContactTolerance);
  using B = std::array<Index, 2>;
  CHECK(s.bonds == std::vector<B>{{0, 1}, {1, 2}, {3, 4}, {5, 6}});
  CHECK(s.beam_refs.empty());
  CHECK(s.report.dropped_edges == 0);
  // Rattlers whose pairs are not in order of the rattler: 0 and 2 nearest each other, 1
  // nearest to 3, which touches 4. One bond each pair.
  Sample t;
  t.position = {Vec3(0, 0, 0), Vec3(0, 20, 0), Vec3(2.1, 0, 0), Vec3(2.2, 20, 0), Vec3(4.2, 20, 0)};
  t.radius.assign(5, 1.0);
  bond_contacts(t, kContactTolerance);
  CHECK(t.bonds == std::vector<B>{{0, 2}, {1, 3}, {3, 4}});
}

TEST_CASE("pair search finds exactly the pairs within range in (i j) order", "[sample]") {
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int flat = 0; flat < 2; ++flat) {
    std::vector<Vec3> p(600);
    for (Vec3& q : p) q = Vec3(10.0 * u(g), 7.0 * u(g), flat ? 2.5 : 5.0 * u(g));
    for (const double range : {0.37, 1.0, 2.9}) {
      const auto pairs =
          detail::find_pairs(p, range, [](std::size_t, std::size_t, double) { return true; });
      std::vector<std::array<Index, 2>> expected;
      for (std::size_t i = 0; i < p.size(); ++i)
        for (std::size_t j = i + 1; j < p.size(); ++j)
          if ((p[i] - p[j]).squaredNorm() < range * range)
            expected.push_back({static_cast<Index>(i), static_cast<Index>(j)});
      INFO("range " << range << ", flat " << flat << ": " << pairs.size() << " pairs, "
                    << expected.size() << " expected");
      CHECK((pairs == expected));
    }
  }
  // bond_cutoff of a lattice in a scrambled order: sorted, i < j.
  SampleSpec spec = box_spec(5 * kSpacing, 4 * kSpacing, 6 * kSpacing);
  spec.spacing = kSpacing;
  Sample s = build_lattice(spec);
  std::shuffle(s.position.begin(), s.position.end(), g);
  bond_cutoff(s, 1.05);
  CHECK(s.bonds.size() == 4u * 4u * 6u + 5u * 3u * 6u + 5u * 4u * 5u);
  CHECK(std::is_sorted(s.bonds.begin(), s.bonds.end()));
}

TEST_CASE("sc lattice positions are the centred grid in any box", "[sample]") {
  // 3 x 9 x 2 elements of spacing 1 in a 3.7 x 9.2 x 2.9 box: gaps of 0.35, 0.1 and 0.45 at
  // both faces of each axis.
  SampleSpec spec = box_spec(3.7, 9.2, 2.9);
  spec.spacing = 1.0;
  Sample s = build_lattice(spec);
  REQUIRE(s.size() == 54u);
  std::vector<std::array<double, 3>> got, want;
  for (const Vec3& p : s.position) got.push_back({p.x(), p.y(), p.z()});
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 9; ++j)
      for (int k = 0; k < 2; ++k) want.push_back({0.85 + i, 0.6 + j, 0.95 + k});
  std::sort(got.begin(), got.end());
  std::sort(want.begin(), want.end());
  bool same = true;
  for (std::size_t n = 0; n < want.size(); ++n)
    for (int a = 0; a < 3; ++a) same = same && std::abs(got[n][a] - want[n][a]) < 1e-12;
  CHECK(same);
  // Ten spacings of 0.1 (not binary exact) in a box of 1: ten a row, touching both faces.
  spec = box_spec(1.0, 1.0, 1.0);
  spec.spacing = 0.1;
  CHECK(build_lattice(spec).size() == 1000u);
  // A cylinder's lattice is on its axis: (x, 0, 0) elements, symmetric in y and z.
  for (LatticeKind kind : {LatticeKind::sc, LatticeKind::hcp}) {
    spec = cylinder_spec(3.0, 6.0);
    spec.spacing = 1.0;
    spec.lattice = kind;
    s = build_lattice(spec);
    int on_axis = 0;
    for (const Vec3& p : s.position) on_axis += p.y() == 0.0 && p.z() == 0.0;
    CHECK(on_axis == 6);
  }
  // Spacing must be finite; a hcp lattice's cell is a³/√2 (2.1e8 elements in 1.5e8 a³).
  spec = box_spec(1.0, 1.0, 1.0);
  spec.spacing = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(build_lattice(spec),
                    Contains("sample.spacing: lattice spacing must be positive"));
  spec = box_spec(1500.0, 1000.0, 100.0);
  spec.spacing = 1.0;
  spec.lattice = LatticeKind::hcp;
  CHECK_THROWS_WITH(check_sample_spec(spec), Contains("more than the 2e8 supported"));
}

TEST_CASE("hcp lattice count and layers in a box sized to whole rows", "[sample]") {
  // a = 1: rows along x at pitch 1 (odd rows and odd layers offset by 1/2), rows at pitch
  // h = √3/2 along z, layers at pitch v = √(2/3) along y. A box (n + 1/2) x (1 + (L − 1/2) v) x
  // (1 + (m − 1/2) h) holds n per row, m rows a layer and L layers: n·m·L elements.
  const double h = std::sqrt(3.0) / 2.0, v = std::sqrt(2.0 / 3.0);
  const int n = 3, m = 3, layers = 24;
  SampleSpec spec = box_spec(n + 0.5, 1.0 + (layers - 0.5) * v, 1.0 + (m - 0.5) * h);
  spec.spacing = 1.0;
  spec.lattice = LatticeKind::hcp;
  Sample s = build_lattice(spec);
  CHECK(s.size() == static_cast<std::size_t>(n * m * layers));
  std::vector<double> ys;
  for (const Vec3& p : s.position) ys.push_back(p.y());
  std::sort(ys.begin(), ys.end());
  ys.erase(
      std::unique(ys.begin(), ys.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }),
      ys.end());
  REQUIRE(ys.size() == static_cast<std::size_t>(layers));
  for (std::size_t k = 1; k < ys.size(); ++k) CHECK(ys[k] - ys[k - 1] == Approx(v));
  // No two closer than a; each has a neighbour at exactly a.
  bool spaced = true, touched = true;
  for (std::size_t i = 0; i < s.size(); ++i) {
    double nearest = 1e300;
    for (std::size_t j = 0; j < s.size(); ++j)
      if (j != i) nearest = std::min(nearest, (s.position[i] - s.position[j]).norm());
    spaced = spaced && nearest > 1.0 - 1e-9;
    touched = touched && nearest < 1.0 + 1e-9;
  }
  CHECK(spaced);
  CHECK(touched);
}

TEST_CASE("spatial sort follows the Morton curve with x fastest", "[sample]") {
  // The eight corners of a cube, given in reverse order: corner k = (k & 1, k >> 1 & 1, k >> 2).
  Sample s;
  for (int k = 7; k >= 0; --k) s.position.push_back(Vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
  s.radius.assign(8, 0.1);
  sort_spatially(s);
  bool order = true;
  for (int k = 0; k < 8; ++k)
    order =
        order && s.position[static_cast<std::size_t>(k)] == Vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1);
  CHECK(order);
  // 21 bits an axis: points 1e-5 of the extent apart along x are still told apart.
  Sample t;
  t.position = {Vec3(0.5 + 1e-5, 0, 0), Vec3(0.5, 0, 0), Vec3(0, 0, 0), Vec3(1, 1, 1)};
  t.radius.assign(4, 0.1);
  sort_spatially(t);
  CHECK(t.position[1] == Vec3(0.5, 0, 0));
  CHECK(t.position[2] == Vec3(0.5 + 1e-5, 0, 0));
}

// The end faces hold every sphere with no tolerance (the clamp in metres after the scaling
// back from r̄ units), whatever the seed.
TEST_CASE("random cylinder packings end inside their end faces exactly", "[sample]") {
  int outside = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    SampleSpec spec = random_spec(cylinder_spec(4.3e-6, 7.1e-6), 300, BondingKind::contacts, seed);
    spec.volume_fraction = 0.5;
    const Sample s = build_random(spec);
    for (std::size_t i = 0; i < s.size(); ++i)
      outside += !(s.position[i].x() >= s.radius[i] && s.position[i].x() <= 7.1e-6 - s.radius[i]);
  }
  CHECK(outside == 0);
}

// The packing's Verlet list (skin 0.3 r̄) must be rebuilt before a pair it lacks can touch:
// two spheres approaching each other close their gap by twice the largest displacement, and
// growing radii close it by twice the growth of the largest radius; the two add up. Two unit
// spheres 0.31 apart (just outside the list) in a box far from its faces.
TEST_CASE("random packing rebuilds its Verlet list before a missed pair can touch", "[sample]") {
  ShapeSpec box;
  box.kind = ShapeKind::box;
  box.size = Vec3(20.0, 20.0, 20.0);
  const std::vector<double> r0{1.0, 1.0};
  const std::vector<Vec3> x0{{8.845, 10.0, 10.0}, {11.155, 10.0, 10.0}};
  const auto approached = [&](double each) {
    return std::vector<Vec3>{x0[0] + Vec3(each, 0.0, 0.0), x0[1] - Vec3(each, 0.0, 0.0)};
  };
  SECTION("approach by 0.16 each: the gap closes by 0.32 and the pair touches") {
    const detail::VerletProbe p = detail::probe_verlet_list(box, x0, r0, approached(0.16), 1.0);
    CHECK(p.contacts == 2.0);  // both ends
    CHECK(p.builds == 2);
  }
  SECTION("approach by 0.1 each: the list is kept and no pair touches") {
    const detail::VerletProbe p = detail::probe_verlet_list(box, x0, r0, approached(0.1), 1.0);
    CHECK(p.contacts == 0.0);
    CHECK(p.builds == 1);
  }
  SECTION("radii grown by 16 %: the gap closes by 0.32 and the pair touches") {
    const detail::VerletProbe p = detail::probe_verlet_list(box, x0, r0, x0, 1.16);
    CHECK(p.contacts == 2.0);
    CHECK(p.builds == 2);
  }
  SECTION("radii grown by 10 %: the list is kept and no pair touches") {
    const detail::VerletProbe p = detail::probe_verlet_list(box, x0, r0, x0, 1.1);
    CHECK(p.contacts == 0.0);
    CHECK(p.builds == 1);
  }
  SECTION("approach by 0.08 each and 8 % growth: neither alone, together 0.32") {
    const detail::VerletProbe p = detail::probe_verlet_list(box, x0, r0, approached(0.08), 1.08);
    CHECK(p.contacts == 2.0);
    CHECK(p.builds == 2);
  }
}

// The same rebuild rule through the packer's own FIRE steps, which track the displacement
// since the list's build themselves: a unit sphere pressed 0.5 into the x = 0 face is pushed
// towards a second one 0.31 away (just outside the list), so it touches it before it leaves
// the face. After every iteration count the list must see exactly the touching pairs that a
// brute-force count of the returned positions finds.
TEST_CASE("random packing's FIRE steps rebuild the Verlet list before a missed pair can touch",
          "[sample]") {
  ShapeSpec box;
  box.kind = ShapeKind::box;
  box.size = Vec3(20.0, 20.0, 20.0);
  const std::vector<double> r0{1.0, 1.0};
  const std::vector<Vec3> x0{{0.5, 10.0, 10.0}, {2.81, 10.0, 10.0}};
  int touching_runs = 0;
  for (int iterations = 1; iterations <= 80; ++iterations) {
    const detail::VerletRelaxProbe p = detail::probe_verlet_relax(box, x0, r0, iterations);
    REQUIRE(p.position.size() == 2);
    const double d = (p.position[1] - p.position[0]).norm();
    const double brute = d < 2.0 ? 2.0 : 0.0;  // both ends
    INFO("iterations " << iterations << ", distance " << d << ", builds " << p.builds);
    CHECK(p.contacts == brute);
    if (brute > 0.0) {
      ++touching_runs;
      CHECK(p.builds >= 2);
    }
  }
  CHECK(touching_runs > 0);  // the collision happens inside the sweep
}

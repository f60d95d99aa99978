// Analytic single-beam tests of the cohesive Euler–Bernoulli beam law (DESIGN.md 3.2),
// for random orientations of the pair and of the element frames.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "core/model/beam_batch.hpp"
#include "core/model/beam_law.hpp"
#include "core/model/rankine_criterion.hpp"
#include "core/state/state.hpp"

using namespace granosim;

namespace {

constexpr double kE = 100e9;  // Pa
constexpr double kNu = 0.25;
constexpr double kL = 2e-6;   // m
constexpr double kR = 1e-6;   // element radius, m

Vec3 random_unit(std::mt19937_64& g) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vec3(n(g), n(g), n(g)).normalized();
}

Quat random_rotation(std::mt19937_64& g) {
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  return Quat(Eigen::AngleAxisd(u(g), random_unit(g)));
}

// Two elements at distance kL along a random direction, with random body frames.
struct Pair {
  Elements el;
  BeamRef ref;
  Vec3 n0;
  BeamMaterial mat = BeamMaterial::from(kE, kNu);
  Section sec = Section::of(0.0);

  explicit Pair(std::mt19937_64& g) {
    el.resize(2);
    n0 = random_unit(g);
    el.position[0] = Vec3(1e-6, -2e-6, 3e-6);
    el.position[1] = el.position[0] + kL * n0;
    el.orientation[0] = random_rotation(g);
    el.orientation[1] = random_rotation(g);
    el.radius = {kR, kR};
    ref = make_beam_ref(el, 0, 1, 0.5);
    sec = Section::of(ref.radius);
  }
  BeamLoads loads(const Vec3& p1, const Quat& q1, const Vec3& p2, const Quat& q2) const {
    return beam_loads({p1, q1.toRotationMatrix()}, {p2, q2.toRotationMatrix()}, ref, mat);
  }
  BeamLoads loads() const {
    return loads(el.position[0], el.orientation[0], el.position[1], el.orientation[1]);
  }
  double EA() const { return kE * sec.area; }
  double EI() const { return kE * sec.inertia; }
  double GJ() const { return mat.shear_modulus * sec.polar; }
  // A unit vector ⊥ n0.
  Vec3 transverse(std::mt19937_64& g) const {
    const Vec3 a = random_unit(g);
    return (a - a.dot(n0) * n0).normalized();
  }
};

}  // namespace

TEST_CASE("beam: zero loads under rigid translation and rotation", "[beam]") {
  std::mt19937_64 g(1);
  for (int trial = 0; trial < 50; ++trial) {
    Pair p(g);
    const Quat Q = random_rotation(g);
    const Vec3 c = 1e-5 * random_unit(g);
    const BeamLoads L = p.loads(Q * p.el.position[0] + c, Q * p.el.orientation[0],
                                Q * p.el.position[1] + c, Q * p.el.orientation[1]);
    // Round-off scale: the force of a unit strain is EA; moments scale with EA·L.
    CHECK(L.force1.norm() < 1e-9 * p.EA());
    CHECK(L.torque1.norm() < 1e-9 * p.EA() * kL);
    CHECK(L.torque2.norm() < 1e-9 * p.EA() * kL);
    CHECK(std::abs(L.energy) < 1e-15 * p.EA() * kL);
  }
}

TEST_CASE("beam: force and moment balance to round-off", "[beam]") {
  std::mt19937_64 g(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    Pair p(g);
    // A large arbitrary deformation: both ends moved and rotated.
    const Vec3 p1 = p.el.position[0] + 0.1 * kL * random_unit(g);
    const Vec3 p2 = p.el.position[1] + 0.1 * kL * random_unit(g);
    const Quat q1 = Quat(Eigen::AngleAxisd(0.3 * u(g), random_unit(g))) * p.el.orientation[0];
    const Quat q2 = Quat(Eigen::AngleAxisd(0.3 * u(g), random_unit(g))) * p.el.orientation[1];
    const BeamLoads L = p.loads(p1, q1, p2, q2);
    const Vec3 f2 = -L.force1;
    const Vec3 moment = p1.cross(L.force1) + p2.cross(f2) + L.torque1 + L.torque2;
    const double scale = L.force1.norm() * (p1.norm() + p2.norm()) + L.torque1.norm() +
                         L.torque2.norm();
    REQUIRE(scale > 0.0);
    CHECK(moment.norm() < 1e-13 * scale);
    CHECK((L.force1 + f2).norm() == 0.0);
  }
}

TEST_CASE("beam: axial stiffness EA/L0", "[beam]") {
  std::mt19937_64 g(3);
  for (int trial = 0; trial < 20; ++trial) {
    Pair p(g);
    const double delta = 1e-6 * kL;
    const BeamLoads L = p.loads(p.el.position[0], p.el.orientation[0],
                                p.el.position[1] + delta * p.n0, p.el.orientation[1]);
    const Vec3 expected = p.EA() * delta / kL * p.n0;  // element 1 pulled towards 2
    CHECK((L.force1 - expected).norm() < 1e-6 * expected.norm());
    CHECK(L.axial == Approx(p.EA() * delta / kL).epsilon(1e-9));
    CHECK(L.torque1.norm() < 1e-9 * expected.norm() * kL);
  }
}

TEST_CASE("beam: torsion stiffness GJ/L0", "[beam]") {
  std::mt19937_64 g(4);
  for (int trial = 0; trial < 20; ++trial) {
    Pair p(g);
    const double phi = 1e-5;  // rad, element 2 twisted about the beam axis
    const Quat q2 = Quat(Eigen::AngleAxisd(phi, p.n0)) * p.el.orientation[1];
    const BeamLoads L = p.loads(p.el.position[0], p.el.orientation[0], p.el.position[1], q2);
    const double Mt = p.GJ() * phi / kL;
    CHECK(L.twist_moment == Approx(Mt).epsilon(1e-6));
    CHECK((L.torque2 + Mt * p.n0).norm() < 1e-6 * Mt);
    CHECK((L.torque1 - Mt * p.n0).norm() < 1e-6 * Mt);
    CHECK(L.force1.norm() < 1e-6 * Mt / kL);
  }
}

TEST_CASE("beam: clamped ends with transverse offset, F = 12 EI delta / L^3", "[beam]") {
  std::mt19937_64 g(5);
  for (int trial = 0; trial < 20; ++trial) {
    Pair p(g);
    const Vec3 t = p.transverse(g);
    const double delta = 1e-6 * kL;
    const BeamLoads L = p.loads(p.el.position[0], p.el.orientation[0],
                                p.el.position[1] + delta * t, p.el.orientation[1]);
    const double F = 12.0 * p.EI() * delta / (kL * kL * kL);
    // Element 2 is pushed back (−t), element 1 pulled along +t.
    CHECK((L.force1 - F * t).norm() < 1e-5 * F);
    // Each clamped end carries the moment 6 EI δ / L².
    const double M = 6.0 * p.EI() * delta / (kL * kL);
    CHECK(L.moment1.norm() == Approx(M).epsilon(1e-5));
    CHECK(L.moment2.norm() == Approx(M).epsilon(1e-5));
  }
}

TEST_CASE("beam: cantilever tip load, delta = FL^3/(3EI), theta = FL^2/(2EI)", "[beam]") {
  std::mt19937_64 g(6);
  for (int trial = 0; trial < 10; ++trial) {
    Pair p(g);
    const Vec3 t = p.transverse(g);
    const double F = 1e-6 * 3.0 * p.EI() / (kL * kL);  // δ/L = 1e-6: geometrically linear
    // Solve equilibrium of the free tip (element 2): f2 + F t = 0 and T2 = 0, by Newton on
    // (u, r): tip displacement and rotation vector, with a finite-difference Jacobian.
    Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
    auto residual = [&](const Eigen::Matrix<double, 6, 1>& s) {
      const Vec3 u = s.head<3>() * kL;
      const Vec3 r = s.tail<3>();
      const Quat dq = r.norm() > 0 ? Quat(Eigen::AngleAxisd(r.norm(), r.normalized()))
                                   : Quat::Identity();
      const BeamLoads L = p.loads(p.el.position[0], p.el.orientation[0], p.el.position[1] + u,
                                  dq * p.el.orientation[1]);
      Eigen::Matrix<double, 6, 1> res;
      res.head<3>() = (-L.force1 + F * t) / F;
      res.tail<3>() = L.torque2 / (F * kL);
      return res;
    };
    for (int it = 0; it < 8; ++it) {
      const auto r0 = residual(x);
      if (r0.norm() < 1e-10) break;
      Eigen::Matrix<double, 6, 6> J;
      for (int k = 0; k < 6; ++k) {
        auto xp = x;
        const double h = 1e-9;
        xp[k] += h;
        J.col(k) = (residual(xp) - r0) / h;
      }
      x -= J.fullPivLu().solve(r0);
    }
    REQUIRE(residual(x).norm() < 1e-6);
    const Vec3 u = x.head<3>() * kL;
    const double delta = F * kL * kL * kL / (3.0 * p.EI());
    const double theta = F * kL * kL / (2.0 * p.EI());
    CHECK(u.dot(t) == Approx(delta).epsilon(1e-4));
    CHECK(x.tail<3>().norm() == Approx(theta).epsilon(1e-4));
    // The tip rotates about n0 × t (bending towards t).
    CHECK(x.tail<3>().normalized().dot(p.n0.cross(t)) == Approx(1.0).epsilon(1e-6));
  }
}

TEST_CASE("beam: end rotation is robust for tiny and large angles", "[beam]") {
  const Vec3 n = Vec3::UnitX();
  CHECK(end_rotation(n, n).norm() == 0.0);
  const double a = 1e-12;
  const Vec3 e(std::cos(a), std::sin(a), 0.0);
  CHECK(end_rotation(n, e).z() == Approx(a).epsilon(1e-9));
  const double b = 2.5;
  const Vec3 e2(std::cos(b), std::sin(b), 0.0);
  CHECK(end_rotation(n, e2).z() == Approx(b).epsilon(1e-12));
}

// The small-angle series (below 0.01 rad) and the atan2 branch must agree with atan2 to
// round-off on both sides of the switch: a truncated series or a switch moved to 0.1 rad
// is off by 1e-13 to 1e-11 near its edge, far below the closed-form tests' tolerances.
// 2e-15 relative is about 9 ulp (the series adds a few roundings; atan2 itself is within
// 1 ulp); the series' own truncation, t^10/11 at t = 0.01, is 1e-21.
TEST_CASE("beam: end rotation and twist angle equal atan2 to round-off across the series switch",
          "[beam]") {
  const Vec3 n = Vec3::UnitX();
  for (double a : {1e-7, 1e-4, 3e-3, 0.0099, 0.0101, 0.03, 0.099, 0.3, 1.5, 3.0}) {
    CAPTURE(a);
    const double c = std::cos(a), s = std::sin(a);
    const double exact = std::atan2(s, c);
    const Vec3 e(c, s, 0.0);
    const Vec3 r = end_rotation(n, e);
    CHECK(std::abs(r.z() - exact) <= 2e-15 * exact);
    CHECK(r.x() == 0.0);
    CHECK(r.y() == 0.0);
    // The twist angle, signed, from the same pair of arguments.
    CHECK(std::abs(detail::angle_of(s, c) - exact) <= 2e-15 * exact);
    CHECK(std::abs(detail::angle_of(-s, c) + exact) <= 2e-15 * exact);
    // A scaled pair gives the same angle (the twist's projections are not normalised).
    CHECK(std::abs(detail::angle_of(3.5 * s, 3.5 * c) - exact) <= 2e-15 * exact);
  }
}

// The vector force loop (core/model/beam_batch.hpp) against the reference beam_loads():
// random element frames at creation (the R_k R_k0ᵀ path), deformed states with small
// rotations (series lanes) and large ones (the exact fallback), broken beams, and a beam
// count that leaves a partial last block.
TEST_CASE("beam: batch evaluation equals the reference beam law", "[beam]") {
  std::mt19937_64 g(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const bool identity0 : {true, false}) {
    for (const double rot : {1e-4, 3e-3, 0.3}) {
      const std::size_t n = 40;
      Elements el;
      el.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        el.position[i] = kL * Vec3(u(g), u(g), u(g)) * 3.0;
        el.radius[i] = kR * (1.0 + 0.2 * u(g));
        if (!identity0) el.orientation[i] = random_rotation(g);
      }
      Beams bm;
      const std::size_t m = 8 * 4 + 5;  // four full blocks and a partial one
      bm.resize(m);
      for (std::size_t b = 0; b < m; ++b) {
        bm.first[b] = static_cast<Index>(b % n);
        bm.second[b] = static_cast<Index>((b * 7 + 3) % n);
        if (bm.first[b] == bm.second[b]) bm.second[b] = static_cast<Index>((b + 1) % n);
        bm.ref[b] = make_beam_ref(el, bm.first[b], bm.second[b], 0.6);
      }
      for (std::size_t b = 0; b < m; b += 9) bm.intact[b] = 0;
      const BeamMaterial mat = BeamMaterial::from(kE, kNu);
      const BeamBatch batch(bm, el.orientation, mat);
      // Deform: move and rotate every element.
      for (std::size_t i = 0; i < n; ++i) {
        el.position[i] += 1e-3 * kL * Vec3(u(g), u(g), u(g));
        el.orientation[i] =
            (Quat(Eigen::AngleAxisd(rot * u(g), random_unit(g))) * el.orientation[i]).normalized();
      }
      HugeVector<ElementPose> pose(n);
      batch.poses(el, pose);
      batch.evaluate_blocks(0, batch.block_count(), pose, bm, mat);
      for (std::size_t b = 0; b < m; ++b) {
        const auto i = static_cast<std::size_t>(bm.first[b]);
        const auto j = static_cast<std::size_t>(bm.second[b]);
        if (!bm.intact[b]) {
          CHECK(bm.load[b].force1.norm() == 0.0);
          CHECK(bm.load[b].torque1.norm() == 0.0);
          CHECK(bm.load[b].torque2.norm() == 0.0);
          continue;
        }
        const BeamLoads L =
            beam_loads({el.position[i], el.orientation[i].toRotationMatrix()},
                       {el.position[j], el.orientation[j].toRotationMatrix()}, bm.ref[b], mat);
        // Scales: the force and moment magnitudes of this deformation; agreement to 1e-9 of
        // them (the two evaluations differ in rounding only, through R R0ᵀ and reciprocals).
        const double fs = std::max(L.force1.norm(), 1e-30);
        const double ts = std::max({L.torque1.norm(), L.torque2.norm(), 1e-30});
        INFO("beam " << b << ", rotation " << rot << ", identity frames " << identity0);
        CHECK((bm.load[b].force1 - L.force1).norm() <= 1e-9 * fs);
        CHECK((bm.load[b].torque1 - L.torque1).norm() <= 1e-9 * ts);
        CHECK((bm.load[b].torque2 - L.torque2).norm() <= 1e-9 * ts);
      }
    }
  }
}

// The huge-page arrays of the force loop (core/state/huge_pages.hpp) behave as std::vector:
// below and above the 2 MiB threshold, for an over-aligned element type, through growth,
// copy and release (the sanitizer build checks the allocate/free pairing).
TEST_CASE("state: huge-page vectors hold, align and copy like std::vector", "[state]") {
  struct alignas(64) Wide {
    double v[8];
  };
  for (const std::size_t n : {std::size_t{10}, std::size_t{1} << 19}) {  // 80 B .. 32 MiB
    HugeVector<Wide> a(n);
    REQUIRE(a.size() == n);
    CHECK(reinterpret_cast<std::uintptr_t>(a.data()) % alignof(Wide) == 0);
    CHECK(a.front().v[0] == 0.0);  // value-initialised
    CHECK(a.back().v[7] == 0.0);
    for (std::size_t i = 0; i < n; ++i) a[i].v[i % 8] = static_cast<double>(i);
    const HugeVector<Wide> b = a;
    CHECK(b[n - 1].v[(n - 1) % 8] == static_cast<double>(n - 1));
    a.resize(2 * n);  // grows into a new block, the values moved
    CHECK(a[n - 1].v[(n - 1) % 8] == static_cast<double>(n - 1));
    CHECK(a[2 * n - 1].v[0] == 0.0);
  }
  HugeVector<double> big((std::size_t{3} << 20) / sizeof(double), 1.5);  // 3 MiB
  double sum = 0.0;
  for (const double x : big) sum += x;
  CHECK(sum == 1.5 * static_cast<double>(big.size()));
}

namespace {

// One beam of length kL along x between identity frames, beam radius kR (ratio 1).
struct AxisBeam {
  Elements el;
  BeamRef ref;
  BeamMaterial mat = BeamMaterial::from(kE, kNu);
  Section sec = Section::of(0.0);
  double L0 = kL;
  AxisBeam() {
    el.resize(2);
    el.position[1] = Vec3(kL, 0, 0);
    el.radius = {kR, kR};
    ref = make_beam_ref(el, 0, 1, 1.0);
    sec = Section::of(ref.radius);
  }
  double EI() const { return kE * sec.inertia; }
  double EA() const { return kE * sec.area; }
  double GJ() const { return mat.shear_modulus * sec.polar; }
  BeamLoads loads(const Vec3& x2, const Quat& q1, const Quat& q2) const {
    return beam_loads({el.position[0], q1.toRotationMatrix()}, {x2, q2.toRotationMatrix()}, ref,
                      mat);
  }
};

// A full vector block: 8 parallel beams of length kL along x, radius ratio 0.5, identity
// frames at formation. evaluate() turns every first end by q1 and second end by q2 and runs
// the batch on that state.
struct XBlock {
  static constexpr std::size_t m = 8;
  Elements el;
  Beams bm;
  BeamMaterial mat = BeamMaterial::from(kE, kNu);
  XBlock() {
    el.resize(2 * m);
    bm.resize(m);
    for (std::size_t b = 0; b < m; ++b) {
      el.position[2 * b] = Vec3(0, 1e-5 * static_cast<double>(b), 0);
      el.position[2 * b + 1] = el.position[2 * b] + Vec3(kL, 0, 0);
      el.radius[2 * b] = el.radius[2 * b + 1] = kR;
    }
    for (std::size_t b = 0; b < m; ++b) {
      bm.first[b] = static_cast<Index>(2 * b);
      bm.second[b] = static_cast<Index>(2 * b + 1);
      bm.ref[b] = make_beam_ref(el, bm.first[b], bm.second[b], 0.5);
    }
  }
  void evaluate(const Quat& q1, const Quat& q2) {
    const BeamBatch batch(bm, el.orientation, mat);
    for (std::size_t b = 0; b < m; ++b) {
      el.orientation[2 * b] = q1;
      el.orientation[2 * b + 1] = q2;
    }
    HugeVector<ElementPose> pose(el.size());
    batch.poses(el, pose);
    batch.evaluate_blocks(0, batch.block_count(), pose, bm, mat);
  }
};

}  // namespace

// Only end 2 rotated by θ about z (chord unchanged): θ1 = 0, θ2 = θ ẑ, so M1 = (2EI/L0) θ ẑ
// and M2 = (4EI/L0) θ ẑ, unequal (the clamped offset has |M1| = |M2|), so M1 and M2 cannot
// be exchanged unnoticed.
TEST_CASE("beam: one rotated end gives M1 = 2EI theta / L0, M2 = 4EI theta / L0", "[beam]") {
  const AxisBeam b;
  const double th = 1e-4;
  const BeamLoads L =
      b.loads(b.el.position[1], Quat::Identity(), Quat(Eigen::AngleAxisd(th, Vec3::UnitZ())));
  const Vec3 M1 = 2.0 * b.EI() * th / b.L0 * Vec3::UnitZ();
  const Vec3 M2 = 4.0 * b.EI() * th / b.L0 * Vec3::UnitZ();
  CHECK((L.moment1 - M1).norm() <= 1e-9 * M1.norm());
  CHECK((L.moment2 - M2).norm() <= 1e-9 * M2.norm());
  CHECK((L.torque1 + M1).norm() <= 1e-9 * M1.norm());
  CHECK((L.torque2 + M2).norm() <= 1e-9 * M2.norm());
}

// The bending energy with its θ1·θ2 coupling term and the torsion energy GJψ²/(2L0).
TEST_CASE("beam: beam energy of clamped offset and of pure twist in closed form", "[beam]") {
  const AxisBeam b;
  // Clamped ends, end 2 offset by δ along y: θ1 = θ2 = −atan(δ/L0) ẑ,
  // U = ½EA L0 ε² + (2EI/L0)·3θ² = ½EA L0 ε² + 6EIθ²/L0.
  const double delta = 1e-6 * b.L0;
  const BeamLoads L = b.loads(Vec3(b.L0, delta, 0), Quat::Identity(), Quat::Identity());
  const double th = std::atan2(delta, b.L0);
  const double eps = (std::hypot(b.L0, delta) - b.L0) / b.L0;
  const double U = 0.5 * b.EA() * b.L0 * eps * eps + 6.0 * b.EI() * th * th / b.L0;
  CHECK(L.energy == Approx(U).epsilon(1e-9));
  // Pure twist ψ about the axis: U = GJψ²/(2L0).
  const double psi = 1e-4;
  const BeamLoads T =
      b.loads(b.el.position[1], Quat::Identity(), Quat(Eigen::AngleAxisd(psi, Vec3::UnitX())));
  CHECK(T.energy == Approx(0.5 * b.GJ() * psi * psi / b.L0).epsilon(1e-9));
  // One rotated end: U = (2EI/L0) θ².
  const BeamLoads R =
      b.loads(b.el.position[1], Quat::Identity(), Quat(Eigen::AngleAxisd(psi, Vec3::UnitZ())));
  CHECK(R.energy == Approx(2.0 * b.EI() * psi * psi / b.L0).epsilon(1e-9));
}

// The rotation of an end pointing exactly backwards is defined as zero (no NaN).
TEST_CASE("beam: end rotation of an antiparallel end is zero, not NaN", "[beam]") {
  const Vec3 r = end_rotation(Vec3::UnitX(), -Vec3::UnitX());
  CHECK(r.allFinite());
  CHECK(r.norm() == 0.0);
}

// A lane whose twist leaves the series range (0.01 rad) with both bending angles inside it
// goes to beam_loads() as well. A full block of 8 beams along x, each second
// end twisted by ψ = 0.5 rad only: Mt = GJ atan(tan ψ)/L0 = GJψ/L0 exactly.
TEST_CASE("beam: batch lanes with a large twist and no bending match GJ psi / L0", "[beam]") {
  const double psi = 0.5;
  XBlock x;
  x.evaluate(Quat::Identity(), Quat(Eigen::AngleAxisd(psi, Vec3::UnitX())));
  const Beams& bm = x.bm;
  const BeamMaterial& mat = x.mat;
  const std::size_t m = bm.size();
  const Section sec = Section::of(bm.ref[0].radius);
  const double Mt = mat.shear_modulus * sec.polar * psi / kL;
  for (std::size_t b = 0; b < m; ++b) {
    INFO("beam " << b);
    CHECK((bm.load[b].torque1 - Mt * Vec3::UnitX()).norm() <= 1e-9 * Mt);
    CHECK((bm.load[b].torque2 + Mt * Vec3::UnitX()).norm() <= 1e-9 * Mt);
  }
}

// A batch formed with one Poisson ratio refuses to evaluate with another (its GJ was formed with
// the first).
TEST_CASE("beam: the beam batch refuses a material with another shear modulus", "[beam]") {
  const AxisBeam b;
  Beams bm;
  bm.resize(1);
  bm.first[0] = 0;
  bm.second[0] = 1;
  bm.ref[0] = b.ref;
  const BeamBatch batch(bm, b.el.orientation, BeamMaterial::from(kE, kNu));
  HugeVector<ElementPose> pose(2);
  batch.poses(b.el, pose);
  CHECK_THROWS(
      batch.evaluate_blocks(0, batch.block_count(), pose, bm, BeamMaterial::from(100e9, 0.3)));
  CHECK_NOTHROW(
      batch.evaluate_blocks(0, batch.block_count(), pose, bm, BeamMaterial::from(kE, kNu)));
}

// The batch is documented to agree with beam_loads() to round-off for every angle; beyond
// 0.01 rad it must hand the lane to beam_loads() (atan2). With identity frames the
// reference's operations are the lane's own, so agreement is to 1e-13; the truncated
// series at 0.08 rad is off by ~(0.08)¹⁰/11 ≈ 1e-12 relative.
TEST_CASE("beam: batch lanes bent by 0.08 rad agree with beam_loads to 1e-13", "[beam]") {
  // One end bent by 0.08 rad about z (t0 = z: no twist), first end 1, then end 2; the other
  // end and the twist stay in the series range, so only the bent end's angle decides whether
  // the lane goes to beam_loads().
  const Quat bent(Eigen::AngleAxisd(0.08, Vec3::UnitZ()));
  for (const int end : {1, 2}) {
    XBlock x;
    x.evaluate(end == 1 ? bent : Quat::Identity(), end == 2 ? bent : Quat::Identity());
    const Elements& el = x.el;
    const Beams& bm = x.bm;
    for (std::size_t b = 0; b < bm.size(); ++b) {
      const auto i = static_cast<std::size_t>(bm.first[b]),
                 j = static_cast<std::size_t>(bm.second[b]);
      const BeamLoads L =
          beam_loads({el.position[i], el.orientation[i].toRotationMatrix()},
                     {el.position[j], el.orientation[j].toRotationMatrix()}, bm.ref[b], x.mat);
      INFO("end " << end << " bent, beam " << b);
      CHECK((bm.load[b].torque1 - L.torque1).norm() <= 1e-13 * L.torque1.norm());
      CHECK((bm.load[b].torque2 - L.torque2).norm() <= 1e-13 * L.torque2.norm());
      CHECK((bm.load[b].force1 - L.force1).norm() <= 1e-13 * L.force1.norm());
    }
  }
}

// internal_loads() returns the beam law's own internal loads, signs included (the Rankine
// stress only sees |M1| and |M2|).
TEST_CASE("beam: internal_loads recovers N, M1, M2 and Mt of the beam law", "[beam]") {
  const AxisBeam b;
  const Quat q2 =
      Quat(Eigen::AngleAxisd(2e-4, Vec3::UnitZ())) * Quat(Eigen::AngleAxisd(3e-4, Vec3::UnitX()));
  const BeamLoads L =
      b.loads(Vec3(b.L0 * (1 + 1e-4), 1e-10, 0), Quat(Eigen::AngleAxisd(1e-4, Vec3::UnitY())), q2);
  const Vec3 d = Vec3(b.L0 * (1 + 1e-4), 1e-10, 0);
  const BeamInternalLoads il = internal_loads(d.normalized(), L.force1, L.torque1, L.torque2);
  const double ms = std::max(L.moment1.norm(), L.moment2.norm());
  CHECK(il.axial == Approx(L.axial).epsilon(1e-9));
  CHECK(il.twist == Approx(L.twist_moment).epsilon(1e-9));
  CHECK((il.moment1 - L.moment1).norm() <= 1e-9 * ms);
  CHECK((il.moment2 - L.moment2).norm() <= 1e-9 * ms);
}

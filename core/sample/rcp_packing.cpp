// Random close packing (DESIGN.md 3.1; paper section 3: "random close packing", cardinal
// number ≈ 6) and contact bonding.
//
// Method: soft-sphere compaction. Spheres (radii uniform in r̄(1 ± dispersion), rescaled so
// that their volume fraction is exactly the target) are inserted at random at volume fraction
// 0.3, then their radii are scaled up in stages (steps shrinking towards 0.66); after each
// growth the harmonic repulsion energy U = Σ k/2 δ² over overlaps δ, with pairs and with the
// shape's frictionless faces (flat, and the cylinder's curved one; 10× stiffer), is relaxed
// with FIRE (Bitzek et al., PRL 97, 170201, 2006), an inertial descent with strong adaptive
// damping. The last stage is at the target and runs until the mean overlap of touching pairs
// is below 0.4 % of r̄. When the packing jams above that, the radii shrink slowly while it
// relaxes (a volume control on the excess overlap), never by more than 0.0095 in volume
// fraction: the faces lower the attainable density of small samples (a cube of 3000
// elements jams near 0.61, one of 10 000 near 0.62, in the bulk ≈ 0.645). A short polish
// with hard faces (projection) leaves every sphere exactly inside the shape.
//
// Neighbours come from a Verlet list (cell-list build, skin, rebuilt on displacement), so the
// cost is O(N) per iteration. Determinism: the seed drives one std::mt19937_64 whose bits are
// mapped to doubles here (std distributions differ between library versions); each element's
// force is gathered from its neighbour list in a fixed order; global sums are taken over fixed
// blocks of elements and added in block order. Results are bit-identical for any thread count.

// The compaction is chaotic: a last-bit difference grows into another packing. Fused
// multiply-adds (contracted under -march=native) would make the sample depend on the build
// machine, so they are off in this file (the other sums are ordered explicitly, see dot3).
#pragma GCC optimize("fp-contract=off")

#include <omp.h>
#include <stdlib.h>  // getloadavg

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>
#include <sstream>

#include "core/sample/cell_grid.hpp"
#include "core/sample/sample.hpp"
#include "core/state/error.hpp"

namespace granosim {

namespace {

// Largest volume fraction accepted for a random packing (polydisperse frictionless spheres
// jam near 0.64–0.66; beyond it overlaps cannot be relaxed).
constexpr double kMaxRandomFraction = 0.66;

// Uniform double in [0, 1) from the top 53 bits of the engine (portable, unlike
// std::uniform_real_distribution).
double uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

constexpr std::size_t kBlock = 1024;  // fixed reduction blocks (thread-count independent)

// Threads for the packing loops. The FIRE iterations are short and separated by barriers;
// when the machine is oversubscribed (1-minute load above the core count), busy-waiting
// OpenMP threads make them several times slower than one thread, so one is used then. The
// results do not depend on this choice.
int packing_threads() {
  const int threads = omp_get_max_threads();
  double load[1] = {0.0};
  if (threads > 1 && getloadavg(load, 1) == 1 &&
      load[0] > static_cast<double>(omp_get_num_procs()) + 0.5)
    return 1;
  return threads;
}

using Vec4 = Eigen::Vector4d;

// Sums of products in a fixed order (x, y, z). Eigen's vectorised reductions associate
// differently with the instruction set (SSE, AVX), and the packing must not depend on the
// machine it was built for; coefficient-wise operations are exact either way.
inline double dot3(const Vec4& a, const Vec4& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double norm2(const Vec4& a) { return dot3(a, a); }

struct Sums {
  double power = 0.0;     // Σ F·v
  double vv = 0.0;        // Σ |v|²
  double ff = 0.0;        // Σ |F|²
  double overlap = 0.0;   // Σ pair overlaps (each pair twice)
  double contacts = 0.0;  // number of overlapping pair ends
  double max_overlap = 0.0;
  void add(const Sums& o) {
    power += o.power;
    vv += o.vv;
    ff += o.ff;
    overlap += o.overlap;
    contacts += o.contacts;
    max_overlap = std::max(max_overlap, o.max_overlap);
  }
  double mean_overlap() const { return contacts > 0.0 ? overlap / contacts : 0.0; }
};

// Soft-sphere system in units of the mean radius (r̄ = 1, stiffness k = 1, unit masses).
// Positions are stored with the current radius as a fourth component (x, y, z, r): one
// aligned load per neighbour in the force loop.
class Packer {
 public:
  Packer(const ShapeSpec& shape, const std::vector<Vec3>& x, std::vector<double> r0)
      : shape_(shape), r0_(std::move(r0)) {
    const std::size_t n = x.size();
    xr_.resize(n);
    for (std::size_t i = 0; i < n; ++i) xr_[i] << x[i], r0_[i];
    v_.assign(n, Vec4::Zero());
    f_.assign(n, Vec4::Zero());
    r0_max_ = detail::max_of(r0_);
    nblock_ = (n + kBlock - 1) / kBlock;
    partial_.resize(nblock_);
    disp_.resize(nblock_);
    threads_ = n >= kParallelMin ? packing_threads() : 1;
  }

  void set_scale(double scale) {
    scale_ = scale;
    for (std::size_t i = 0; i < xr_.size(); ++i) xr_[i][3] = scale * r0_[i];
  }

  // FIRE until the mean overlap of touching pairs is below mean_tol and the largest below
  // max_tol; or until the overlaps stop decreasing (a jammed state); or max_iter iterations.
  // With min_scale > 0 the radii may also shrink, down to min_scale (see kGain).
  Sums relax(double mean_tol, double max_tol, int max_iter, double min_scale = 0.0) {
    // FIRE parameters (Bitzek et al. 2006), time in units of √(m/k).
    constexpr double dt_max = 0.25, f_inc = 1.1, f_dec = 0.5, alpha0 = 0.2, f_alpha = 0.99;
    constexpr int n_delay = 5;
    // Stall test: every kCheck iterations the mean overlap must drop by kStall (relative).
    constexpr int kCheck = 200;
    constexpr double kStall = 0.03;
    // Volume control (min_scale > 0): after kSettle iterations, every kAdjust iterations the
    // radii shrink by kGain × the mean overlap in excess of kAim × mean_tol (units of r̄).
    constexpr int kSettle = 100, kAdjust = 50;
    constexpr double kGain = 0.05, kAim = 0.8;
    double dt = 0.05, alpha = alpha0;
    int positive = 0;
    std::fill(v_.begin(), v_.end(), Vec4::Zero());
    Sums s = forces();
    const double n = static_cast<double>(xr_.size());
    double checkpoint = s.mean_overlap();
    int it = 0;
    for (; it < max_iter; ++it) {
      if (s.mean_overlap() < mean_tol && s.max_overlap < max_tol) break;
      if (s.ff < 1e-24 * n) break;  // converged with residual overlaps
      if (min_scale > 0.0 && scale_ > min_scale) {
        if (it >= kSettle && it % kAdjust == 0) {
          const double excess = s.mean_overlap() - kAim * mean_tol;
          if (excess > 0.0) set_scale(std::max(min_scale, scale_ * (1.0 - kGain * excess)));
        }
      } else if (it > 0 && it % kCheck == 0) {
        if (s.mean_overlap() > (1.0 - kStall) * checkpoint) break;
        checkpoint = s.mean_overlap();
      }
      double mix_v = 1.0, mix_f = 0.0;
      bool reset = false;
      if (s.power > 0.0) {
        mix_v = 1.0 - alpha;
        mix_f = alpha * std::sqrt(s.vv / std::max(s.ff, 1e-300));
        if (++positive > n_delay) {
          dt = std::min(dt * f_inc, dt_max);
          alpha *= f_alpha;
        }
      } else {
        positive = 0;
        dt *= f_dec;
        alpha = alpha0;
        reset = true;
      }
      step(dt, mix_v, mix_f, reset);
      s = forces();
    }
    iterations_ += it;
#ifdef GRANOSIM_PACKING_LOG  // development trace
    std::fprintf(stderr, "  relax scale=%.5f it=%d mean=%.3g max=%.3g builds=%d\n", scale_, it,
                 s.mean_overlap(), s.max_overlap, builds_);
#endif
    return s;
  }

  double scale() const { return scale_; }
  // For detail::probe_verlet_list: the force evaluation, and a displacement of every sphere
  // as a step makes it (the largest displacement since the list's build is tracked).
  Sums evaluate() { return forces(); }
  void move_to(const std::vector<Vec3>& x) {
    double worst = 0.0;
    for (std::size_t i = 0; i < xr_.size(); ++i) {
      xr_[i].head<3>() = x[i];
      worst = std::max(worst, norm2(xr_[i] - x_build_[i]));
    }
    max_disp_ = std::sqrt(worst);
  }
  // Every sphere exactly inside the shape.
  void confine_all() {
    Vec4 v = Vec4::Zero();
    for (Vec4& q : xr_) confine(q, v);
  }
  // From now on the faces are hard: spheres are projected back inside after each step and
  // lose the outward components of velocity and force.
  void set_hard_walls() {
    hard_walls_ = true;
    confine_all();
  }

  std::size_t size() const { return xr_.size(); }
  Vec3 position(std::size_t i) const { return xr_[i].head<3>(); }
  double radius(std::size_t i) const { return xr_[i][3]; }
  int iterations() const { return iterations_; }
  int builds() const { return builds_; }

 private:
  static constexpr std::size_t kParallelMin =
      8 * kBlock;                        // below, threads cost more than they give
  static constexpr double kSkin = 0.3;   // Verlet skin, units of r̄
  static constexpr double kWall = 10.0;  // face stiffness / pair stiffness

  // Verlet list: all j ≠ i closer than r_i + r_j + skin, in a fixed order.
  void build_list() {
    const std::size_t n = xr_.size();
    std::vector<Vec3> x(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = xr_[i].head<3>();
    const detail::CellGrid grid(x, 2.0 * scale_ * r0_max_ + kSkin);
    std::vector<std::vector<Index>> parts(nblock_);
    list_start_.assign(n + 1, 0);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_) if (threads_ > 1)
    for (std::size_t b = 0; b < nblock_; ++b) {
      auto& out = parts[b];
      const std::size_t end = std::min(n, (b + 1) * kBlock);
      for (std::size_t i = b * kBlock; i < end; ++i) {
        const Vec4 p = xr_[i];
        std::size_t count = 0;
        grid.for_each_near(x[i], [&](Index j) {
          const auto uj = static_cast<std::size_t>(j);
          if (uj == i) return;
          const Vec4 q = xr_[uj];
          const double reach = p[3] + q[3] + kSkin;
          if (norm2(q - p) < reach * reach) {
            out.push_back(j);
            ++count;
          }
        });
        list_start_[i + 1] = count;
      }
    }
    for (std::size_t i = 0; i < n; ++i) list_start_[i + 1] += list_start_[i];
    list_.resize(list_start_[n]);
    auto at = list_.begin();
    for (const auto& part : parts) at = std::copy(part.begin(), part.end(), at);
    x_build_ = xr_;
    scale_build_ = scale_;
    max_disp_ = 0.0;
    built_ = true;
    ++builds_;
  }

  bool list_stale() const {
    if (!built_) return true;
    // Gaps may have shrunk by twice the largest displacement and by the radius growth.
    const double growth = 2.0 * (scale_ - scale_build_) * r0_max_;
    return 2.0 * max_disp_ + growth > kSkin;
  }

  // Harmonic repulsion from neighbours and faces, gathered per element in list order; also
  // the sums FIRE needs (with the velocities as they are).
  Sums forces() {
    if (list_stale()) build_list();
    const std::size_t n = xr_.size();
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1)
    for (std::size_t b = 0; b < nblock_; ++b) {
      Sums s;
      const std::size_t end = std::min(n, (b + 1) * kBlock);
      for (std::size_t i = b * kBlock; i < end; ++i) {
        const Vec4 p = xr_[i];
        Vec4 fi = Vec4::Zero();
        for (std::size_t k = list_start_[i]; k < list_start_[i + 1]; ++k) {
          const Vec4 q = xr_[static_cast<std::size_t>(list_[k])];
          const Vec4 d = p - q;
          const double reach = p[3] + q[3];
          const double d2 = norm2(d);
          if (d2 >= reach * reach) continue;
          const double dist = std::sqrt(d2);
          const double overlap = reach - dist;
          if (dist > 0.0) fi += (overlap / dist) * d;
          s.overlap += overlap;
          s.contacts += 1.0;
          s.max_overlap = std::max(s.max_overlap, overlap);
        }
        fi[3] = 0.0;
        if (hard_walls_)
          project_force(p, fi);
        else
          add_wall_force(p, fi);
        f_[i] = fi;
        s.power += dot3(fi, v_[i]);
        s.vv += norm2(v_[i]);
        s.ff += norm2(fi);
      }
      partial_[b] = s;
    }
    Sums total;
    for (const Sums& s : partial_) total.add(s);
    return total;
  }

  // Frictionless faces, flat (and the cylinder's curved one): a stiff harmonic push-back
  // (kWall × the pair stiffness) keeps penetrations a small fraction of the overlaps.
  void add_wall_force(const Vec4& p, Vec4& f) const {
    const double r = p[3];
    if (shape_.kind == ShapeKind::box) {
      for (int a = 0; a < 3; ++a) {
        if (p[a] < r) f[a] += kWall * (r - p[a]);
        if (p[a] > shape_.size[a] - r) f[a] -= kWall * (p[a] - (shape_.size[a] - r));
      }
      return;
    }
    if (p.x() < r) f.x() += kWall * (r - p.x());
    if (p.x() > shape_.length - r) f.x() -= kWall * (p.x() - (shape_.length - r));
    const double lim = shape_.radius - r;
    const double rho2 = p.y() * p.y() + p.z() * p.z();
    if (rho2 > lim * lim) {
      const double rho = std::sqrt(rho2);
      const double c = kWall * (rho - lim) / rho;
      f.y() -= c * p.y();
      f.z() -= c * p.z();
    }
  }

  // Puts the sphere q (radius q[3]) inside the shape; removes the outward velocity.
  void confine(Vec4& q, Vec4& v) const {
    const double r = q[3];
    if (shape_.kind == ShapeKind::box) {
      for (int a = 0; a < 3; ++a) {
        if (q[a] < r) {
          q[a] = r;
          v[a] = std::max(v[a], 0.0);
        } else if (q[a] > shape_.size[a] - r) {
          q[a] = shape_.size[a] - r;
          v[a] = std::min(v[a], 0.0);
        }
      }
      return;
    }
    if (q.x() < r) {
      q.x() = r;
      v.x() = std::max(v.x(), 0.0);
    } else if (q.x() > shape_.length - r) {
      q.x() = shape_.length - r;
      v.x() = std::min(v.x(), 0.0);
    }
    const double lim = shape_.radius - r;
    const double rho2 = q.y() * q.y() + q.z() * q.z();
    if (rho2 > lim * lim) {
      const double rho = std::sqrt(rho2);
      const double ny = q.y() / rho, nz = q.z() / rho;
      q.y() = lim * ny;
      q.z() = lim * nz;
      const double vn = v.y() * ny + v.z() * nz;
      if (vn > 0.0) {
        v.y() -= vn * ny;
        v.z() -= vn * nz;
      }
    }
  }

  // Hard faces: a sphere against a face keeps only the force components that do not push
  // it through.
  void project_force(const Vec4& p, Vec4& f) const {
    const double r = p[3];
    constexpr double eps = 1e-12;
    if (shape_.kind == ShapeKind::box) {
      for (int a = 0; a < 3; ++a) {
        if (p[a] <= r + eps) f[a] = std::max(f[a], 0.0);
        if (p[a] >= shape_.size[a] - r - eps) f[a] = std::min(f[a], 0.0);
      }
      return;
    }
    if (p.x() <= r + eps) f.x() = std::max(f.x(), 0.0);
    if (p.x() >= shape_.length - r - eps) f.x() = std::min(f.x(), 0.0);
    const double lim = shape_.radius - r;
    const double rho2 = p.y() * p.y() + p.z() * p.z();
    if (rho2 >= (lim - eps) * (lim - eps) && rho2 > 0.0) {
      const double rho = std::sqrt(rho2);
      const double ny = p.y() / rho, nz = p.z() / rho;
      const double fn = f.y() * ny + f.z() * nz;
      if (fn > 0.0) {
        f.y() -= fn * ny;
        f.z() -= fn * nz;
      }
    }
  }

  // FIRE velocity mixing (or a stop with half a step back), then a semi-implicit Euler step.
  void step(double dt, double mix_v, double mix_f, bool reset) {
    const std::size_t n = xr_.size();
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1)
    for (std::size_t b = 0; b < nblock_; ++b) {
      double worst = 0.0;
      const std::size_t end = std::min(n, (b + 1) * kBlock);
      for (std::size_t i = b * kBlock; i < end; ++i) {
        Vec4& v = v_[i];
        if (reset) {
          xr_[i] -= 0.5 * dt * v;
          v.setZero();
        } else {
          v = mix_v * v + mix_f * f_[i];
        }
        v += dt * f_[i];
        // At most 0.1 r̄ per step (the first iterations start from deep overlaps).
        const double travel2 = norm2(v) * dt * dt;
        if (travel2 > 0.01) v *= 0.1 / std::sqrt(travel2);
        xr_[i] += dt * v;
        if (hard_walls_) confine(xr_[i], v);
        worst = std::max(worst, norm2(xr_[i] - x_build_[i]));
      }
      disp_[b] = worst;
    }
    max_disp_ = std::sqrt(*std::max_element(disp_.begin(), disp_.end()));
  }

  ShapeSpec shape_;
  std::vector<Vec4> xr_, v_, f_;  // v_ and f_ have w = 0
  std::vector<double> r0_;        // radii at scale 1
  double r0_max_ = 1.0;
  double scale_ = 1.0;
  std::size_t nblock_ = 0;
  int threads_ = 1;
  std::vector<Sums> partial_;
  std::vector<double> disp_;
  // Verlet list (CSR) and the state it was built in.
  std::vector<std::size_t> list_start_;
  std::vector<Index> list_;
  std::vector<Vec4> x_build_;
  double scale_build_ = 0.0, max_disp_ = 0.0;
  bool built_ = false;
  bool hard_walls_ = false;
  int iterations_ = 0, builds_ = 0;
};

// Shape with lengths divided by unit.
ShapeSpec scaled_shape(const ShapeSpec& shape, double unit) {
  ShapeSpec s = shape;
  s.size /= unit;
  s.radius /= unit;
  s.length /= unit;
  return s;
}

// Uniform random point with the sphere of radius r inside the shape.
Vec3 random_point(const ShapeSpec& shape, double r, std::mt19937_64& g) {
  if (shape.kind == ShapeKind::box) {
    Vec3 p;
    for (int a = 0; a < 3; ++a) p[a] = r + (shape.size[a] - 2.0 * r) * uniform01(g);
    return p;
  }
  const double x = r + (shape.length - 2.0 * r) * uniform01(g);
  const double rho = shape.radius - r;
  for (;;) {
    const double y = rho * (2.0 * uniform01(g) - 1.0), z = rho * (2.0 * uniform01(g) - 1.0);
    if (y * y + z * z <= rho * rho) return {x, y, z};
  }
}

}  // namespace

namespace detail {

VerletProbe probe_verlet_list(const ShapeSpec& shape, const std::vector<Vec3>& x0,
                              const std::vector<double>& r0, const std::vector<Vec3>& x1,
                              double scale1) {
  GRANOSIM_CHECK(x0.size() == r0.size() && x1.size() == r0.size(),
                 "probe_verlet_list: x0, r0 and x1 of one size");
  Packer p(shape, x0, r0);
  p.evaluate();
  p.move_to(x1);
  p.set_scale(scale1);
  const Sums s = p.evaluate();
  return {s.contacts, p.builds()};
}

VerletRelaxProbe probe_verlet_relax(const ShapeSpec& shape, const std::vector<Vec3>& x0,
                                    const std::vector<double>& r0, int iterations) {
  GRANOSIM_CHECK(x0.size() == r0.size(), "probe_verlet_relax: x0 and r0 of one size");
  Packer p(shape, x0, r0);
  p.relax(0.0, 0.0, iterations);
  const Sums s = p.evaluate();
  VerletRelaxProbe out{s.contacts, p.builds(), {}};
  for (std::size_t i = 0; i < p.size(); ++i) out.position.push_back(p.position(i));
  return out;
}

RandomPlan plan_random(const SampleSpec& spec) {
  validate_shape(spec.shape);
  const ShapeSpec& shape = spec.shape;
  const double volume = shape.volume();
  const double phi = spec.volume_fraction;
  const double disp = spec.radius_dispersion;
  std::ostringstream os;
  os.precision(6);
  if (!(phi > 0.0) || !(phi <= kMaxRandomFraction)) {
    os << "sample.volume_fraction: " << phi << " is out of reach of a random packing of spheres"
       << " (random close packing is about 0.64; at most " << kMaxRandomFraction
       << " is accepted, and it must be positive)";
    throw UserError(os.str());
  }
  if (!(disp >= 0.0) || !(disp < 1.0)) {
    os << "sample.radius_dispersion: must be in [0, 1), found " << disp;
    throw UserError(os.str());
  }
  if (spec.elements > 0 && spec.mean_radius > 0.0)
    throw UserError(
        "sample.mean_radius: give either sample.elements or sample.mean_radius, not both "
        "(with sample.volume_fraction, one determines the other)");
  if (spec.elements < 0 || spec.mean_radius < 0.0 ||
      (spec.elements == 0 && !(spec.mean_radius > 0.0)))
    throw UserError(
        "sample.elements: a random sample needs a positive sample.elements or "
        "sample.mean_radius");
  // Mean sphere volume for the uniform law r̄(1 ± disp): 4/3 π r̄³ (1 + disp²).
  const double unit_volume = 4.0 / 3.0 * std::numbers::pi * (1.0 + disp * disp);
  double mean_radius = spec.mean_radius;
  double count = static_cast<double>(spec.elements);
  if (spec.elements > 0)
    mean_radius = std::cbrt(phi * volume / (count * unit_volume));
  else
    count = std::round(phi * volume / (unit_volume * std::pow(mean_radius, 3)));
  // The shape must hold at least two of the largest spheres across its smallest extent.
  const double extent = detail::shape_min_extent(shape);
  const double max_mean = extent / (4.0 * (1.0 + disp));
  if (count < 8.0 || mean_radius > max_mean) {
    const double needed =
        std::max(8.0, std::ceil(phi * volume / (unit_volume * std::pow(max_mean, 3))));
    os << (spec.elements > 0 ? "sample.elements: " : "sample.mean_radius: ") << "too few elements ("
       << count << ", mean radius " << mean_radius << " m) for a random packing of the "
       << (shape.kind == ShapeKind::box ? "box" : "cylinder") << ": its smallest extent (" << extent
       << " m) must hold two of the largest spheres; use at least " << needed << " elements";
    throw UserError(os.str());
  }
  if (count > 2e8) {
    os << (spec.elements > 0 ? "sample.elements: " : "sample.mean_radius: ") << count
       << " elements are more than the 2e8 supported";
    throw UserError(os.str());
  }
  check_memory_for(count, spec.elements > 0 ? "sample.elements" : "sample.mean_radius");
  return {static_cast<std::size_t>(count), mean_radius};
}

}  // namespace detail

Sample build_random(const SampleSpec& spec) {
  const detail::RandomPlan plan = detail::plan_random(spec);
  const std::size_t n = plan.count;
  const double mean_radius = plan.mean_radius;
  const double phi = spec.volume_fraction;
  const double disp = spec.radius_dispersion;
  const ShapeSpec& shape = spec.shape;

  // Radii (units of r̄), rescaled so that the volume fraction is exactly the target.
  std::mt19937_64 gen(spec.seed);
  std::vector<double> r0(n);
  double sum_volume = 0.0;
  for (double& r : r0) {
    r = 1.0 + disp * (2.0 * uniform01(gen) - 1.0);
    sum_volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  }
  const double unit = mean_radius;  // m per internal length unit
  const ShapeSpec box = scaled_shape(shape, unit);
  const double fit = std::cbrt(phi * box.volume() / sum_volume);
  for (double& r : r0) r *= fit;

  // Random insertion at a low volume fraction.
  const double start_fraction = std::min(0.3, phi);
  const double start = std::cbrt(start_fraction / phi);
  std::vector<Vec3> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = random_point(box, start * r0[i], gen);
  {
    // Spatial order for memory locality during the compaction.
    Sample tmp;
    tmp.position = std::move(x);
    tmp.radius = r0;
    sort_spatially(tmp);
    x = std::move(tmp.position);
    r0 = std::move(tmp.radius);
  }

  Packer packer(box, x, std::move(r0));
  // Growth in stages of volume fraction, each relaxed until overlaps are small; the steps
  // shrink as jamming (≈ 0.64–0.66 in the bulk) nears.
  constexpr double kStageMean = 0.002, kStageMax = 0.02;  // units of r̄
  constexpr int kStageIterations = 400;
  // The last 0.015 before the target is left to the final, volume-controlled relaxation.
  constexpr double kStageGap = 0.015;
  for (double stage = start_fraction; stage < phi - kStageGap;
       stage += std::max(0.002, 0.3 * (kMaxRandomFraction - stage))) {
    packer.set_scale(std::cbrt(stage / phi));
    packer.relax(kStageMean, kStageMax, kStageIterations);
  }
  // At the target: relax until the mean overlap is below kGoal. Should the packing jam above
  // it (the faces lower the attainable fraction of small samples), the radii shrink while
  // relaxing, never by more than kMaxShrink in volume fraction. Then a short polish with hard
  // faces, so that no sphere needs to be pushed inside afterwards.
  constexpr double kGoal = 0.004, kMaxShrink = 0.0095;
  constexpr int kFinalIterations = 1500, kPolishIterations = 300;
  const double min_scale = std::cbrt(std::max(phi - kMaxShrink, 0.5 * phi) / phi);
  packer.set_scale(1.0);
  packer.relax(kGoal, kInfinity, kFinalIterations, min_scale);
  packer.set_hard_walls();
  packer.relax(kGoal, kInfinity, kPolishIterations, std::max(min_scale, 0.999 * packer.scale()));
  packer.confine_all();
#ifdef GRANOSIM_PACKING_LOG
  std::fprintf(stderr, "packing: n=%zu iterations=%d builds=%d scale=%.5f\n", n,
               packer.iterations(), packer.builds(), packer.scale());
#endif

  Sample out;
  out.shape = shape;
  out.position.resize(n);
  out.radius.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.position[i] = packer.position(i) * unit;
    out.radius[i] = packer.radius(i) * unit;
  }
  // Scaling back may put a sphere a rounding error outside: clamp again in metres.
  for (std::size_t i = 0; i < n; ++i) {
    Vec3& p = out.position[i];
    const double r = out.radius[i];
    if (shape.kind == ShapeKind::box) {
      for (int a = 0; a < 3; ++a) p[a] = std::clamp(p[a], r, shape.size[a] - r);
    } else {
      p.x() = std::clamp(p.x(), r, shape.length - r);
      const double rho = std::hypot(p.y(), p.z());
      if (rho > shape.radius - r) {
        p.y() *= (shape.radius - r) / rho;
        p.z() *= (shape.radius - r) / rho;
      }
    }
  }
  return out;
}

void bond_contacts(Sample& s, double tolerance) {
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance)) {
    std::ostringstream os;
    os << "contact tolerance must be non-negative, found " << tolerance;
    throw UserError(os.str());
  }
  double mean = 0.0;
  for (double r : s.radius) mean += r;
  if (!s.radius.empty()) mean /= static_cast<double>(s.radius.size());
  const double gap = tolerance * mean;
  const double reach_rattler = kRattlerReach * mean;
  const double range = 2.0 * detail::max_of(s.radius) + std::max(gap, reach_rattler);
  // Every pair within the rattlers' reach, then the contacts among them.
  const auto near =
      detail::find_pairs(s.position, range, [&](std::size_t i, std::size_t j, double d2) {
        const double reach = s.radius[i] + s.radius[j] + std::max(gap, reach_rattler);
        return d2 < reach * reach;
      });
  const std::size_t n = s.position.size();
  std::vector<double> gaps(near.size());
  std::vector<std::uint8_t> bonded(n, 0);
  s.bonds.clear();
  for (std::size_t k = 0; k < near.size(); ++k) {
    const auto i = static_cast<std::size_t>(near[k][0]), j = static_cast<std::size_t>(near[k][1]);
    gaps[k] = (s.position[i] - s.position[j]).norm() - s.radius[i] - s.radius[j];
    if (!(gaps[k] < gap)) continue;
    s.bonds.push_back(near[k]);
    bonded[i] = bonded[j] = 1;
  }
  // Rattlers (elements that touch no other) would float free: bond each to its nearest
  // neighbour within reach (the smallest gap; on a tie the first pair in (i, j) order).
  // `near` is in increasing (i, j) order, so the result does not depend on the thread count.
  std::vector<std::size_t> best(n, near.size());
  for (std::size_t k = 0; k < near.size(); ++k) {
    for (const Index e : near[k]) {
      const auto u = static_cast<std::size_t>(e);
      if (bonded[u]) continue;
      if (best[u] == near.size() || gaps[k] < gaps[best[u]]) best[u] = k;
    }
  }
  std::vector<std::size_t> extra;
  for (std::size_t u = 0; u < n; ++u)
    if (!bonded[u] && best[u] < near.size()) extra.push_back(best[u]);
  std::sort(extra.begin(), extra.end());
  extra.erase(std::unique(extra.begin(), extra.end()), extra.end());  // two rattlers, one pair
  for (std::size_t k : extra) s.bonds.push_back(near[k]);
  std::sort(s.bonds.begin(), s.bonds.end());
  s.beam_refs.clear();
  s.report.dropped_edges = 0;
}

}  // namespace granosim

// Internal to core/sample: a uniform cell grid for neighbour search, and a deterministic
// pair finder built on it. Not part of the public sample interface.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/state/config.hpp"
#include "core/state/error.hpp"
#include "core/state/types.hpp"

namespace granosim::detail {

// Cubic cells of edge >= the requested size over the bounding box of the points. Points are
// bucketed by a stable counting sort, so each cell lists its points in increasing index and
// every traversal order is fixed (determinism, STYLE.md). Points outside the box are clamped
// to the border cells, which keeps the search correct (only slower) for strays.
class CellGrid {
 public:
  CellGrid() = default;
  CellGrid(const std::vector<Vec3>& points, double min_cell) { build(points, min_cell); }

  void build(const std::vector<Vec3>& points, double min_cell) {
    GRANOSIM_CHECK(min_cell > 0.0 && std::isfinite(min_cell), "cell size must be positive");
    lower_ = Vec3::Constant(kHuge);
    Vec3 upper = Vec3::Constant(-kHuge);
    for (const Vec3& p : points) {
      lower_ = lower_.cwiseMin(p);
      upper = upper.cwiseMax(p);
    }
    if (points.empty()) lower_ = upper = Vec3::Zero();
    const Vec3 extent = upper - lower_;
    // Limit the number of cells to a few per point so sparse clouds stay cheap.
    const double max_cells = 4.0 * static_cast<double>(points.size()) + 64.0;
    cell_ = min_cell;
    for (;;) {
      for (int a = 0; a < 3; ++a)
        dims_[a] = std::max<std::int64_t>(1, static_cast<std::int64_t>(extent[a] / cell_));
      if (static_cast<double>(dims_[0]) * static_cast<double>(dims_[1]) *
              static_cast<double>(dims_[2]) <=
          max_cells)
        break;
      cell_ *= 1.25;
    }
    // Cells may be stretched to cover the extent exactly (edge >= cell_).
    for (int a = 0; a < 3; ++a)
      inv_[a] = static_cast<double>(dims_[a]) / std::max(extent[a], 1e-300);
    const std::size_t ncell = static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]);
    start_.assign(ncell + 1, 0);
    cell_of_.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      cell_of_[i] = linear(coords(points[i]));
      ++start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
    items_.resize(points.size());
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < points.size(); ++i)
      items_[fill[cell_of_[i]]++] = static_cast<Index>(i);
  }

  // Calls f(j) for every point j in the 27 cells around p (including p's own cell), in a
  // fixed order. Every point closer to p than the cell size is visited.
  template <class F>
  void for_each_near(const Vec3& p, F&& f) const {
    const std::array<std::int64_t, 3> c = coords(p);
    std::array<std::int64_t, 3> lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<std::int64_t>(0, c[a] - 1);
      hi[a] = std::min<std::int64_t>(dims_[a] - 1, c[a] + 1);
    }
    // The cells of one x-row are contiguous in items_: 9 ranges instead of 27 cells.
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y) {
        const std::size_t row = static_cast<std::size_t>((z * dims_[1] + y) * dims_[0]);
        const std::size_t first = start_[row + static_cast<std::size_t>(lo[0])];
        const std::size_t last = start_[row + static_cast<std::size_t>(hi[0]) + 1];
        for (std::size_t k = first; k < last; ++k) f(items_[k]);
      }
  }

 private:
  static constexpr double kHuge = 1e300;
  std::array<std::int64_t, 3> coords(const Vec3& p) const {
    std::array<std::int64_t, 3> c{};
    for (int a = 0; a < 3; ++a) {
      const double t = (p[a] - lower_[a]) * inv_[a];
      const double top = static_cast<double>(dims_[a] - 1);
      // NaN and strays fall into the border cells.
      c[a] = static_cast<std::int64_t>(t >= 0.0 ? std::min(t, top) : 0.0);
    }
    return c;
  }
  std::size_t linear(const std::array<std::int64_t, 3>& c) const {
    return static_cast<std::size_t>((c[2] * dims_[1] + c[1]) * dims_[0] + c[0]);
  }

  Vec3 lower_ = Vec3::Zero();
  Vec3 inv_ = Vec3::Ones();
  double cell_ = 1.0;
  std::array<std::int64_t, 3> dims_{1, 1, 1};
  std::vector<std::size_t> start_;
  std::vector<std::size_t> cell_of_;
  std::vector<Index> items_;
};

// All pairs (i, j), i < j, with accept(i, j, distance²) true, among points closer than
// max_range. Sorted lexicographically; identical for any thread count.
template <class Accept>
std::vector<std::array<Index, 2>> find_pairs(const std::vector<Vec3>& points, double max_range,
                                             Accept&& accept) {
  const CellGrid grid(points, max_range);
  const std::size_t n = points.size();
  constexpr std::size_t kBlock = 2048;
  const std::size_t nblock = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<std::array<Index, 2>>> parts(nblock);
  const double range2 = max_range * max_range;
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t b = 0; b < nblock; ++b) {
    std::vector<Index> near;
    auto& out = parts[b];
    const std::size_t end = std::min(n, (b + 1) * kBlock);
    for (std::size_t i = b * kBlock; i < end; ++i) {
      near.clear();
      const Vec3& p = points[i];
      grid.for_each_near(p, [&](Index j) {
        if (static_cast<std::size_t>(j) <= i) return;
        const double d2 = (points[static_cast<std::size_t>(j)] - p).squaredNorm();
        if (d2 < range2 && accept(i, static_cast<std::size_t>(j), d2)) near.push_back(j);
      });
      std::sort(near.begin(), near.end());
      for (Index j : near) out.push_back({static_cast<Index>(i), j});
    }
  }
  std::size_t total = 0;
  for (const auto& part : parts) total += part.size();
  std::vector<std::array<Index, 2>> pairs;
  pairs.reserve(total);
  for (const auto& part : parts) pairs.insert(pairs.end(), part.begin(), part.end());
  return pairs;
}

// "[x, y, z]" for messages.
std::string format_vec(const Vec3& v);
// Smallest extent of the shape (box edge, or min(diameter, length) of a cylinder), m.
double shape_min_extent(const ShapeSpec& shape);
// Throws a UserError naming `key` when `count` elements cannot fit in this machine's memory
// (a lower bound of 1 kB per element; a run of a Delaunay sample takes about 2 kB).
void check_memory_for(double count, const std::string& key);

// A random packing's element count and mean radius (m), after the checks of its parameters
// (rcp_packing.cpp; build_random's first step, also run alone by check_sample_spec).
struct RandomPlan {
  std::size_t count = 0;
  double mean_radius = 0.0;
};
RandomPlan plan_random(const SampleSpec& spec);

// Test hook of the packing's Verlet list (rcp_packing.cpp): a packer of spheres at x0 with
// radii r0 (units of r̄, scale 1) evaluates its forces (building the list), its spheres move to
// x1 and its radii scale to scale1, and it evaluates them again. Returned: the overlapping pair
// ends the second evaluation saw (each pair twice) and the list builds so far. A list kept
// while a pair it lacks came into contact misses that contact.
struct VerletProbe {
  double contacts = 0.0;
  int builds = 0;
};
VerletProbe probe_verlet_list(const ShapeSpec& shape, const std::vector<Vec3>& x0,
                              const std::vector<double>& r0, const std::vector<Vec3>& x1,
                              double scale1);
// The same packer run through `iterations` of its own FIRE relaxation (soft faces, no
// convergence stop) from x0, then evaluated once more; the sphere positions are returned too,
// so that a test can count the touching pairs itself. The FIRE step tracks the displacements
// that decide a rebuild.
struct VerletRelaxProbe {
  double contacts = 0.0;
  int builds = 0;
  std::vector<Vec3> position;
};
VerletRelaxProbe probe_verlet_relax(const ShapeSpec& shape, const std::vector<Vec3>& x0,
                                    const std::vector<double>& r0, int iterations);

// Largest element of a non-empty vector.
inline double max_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

}  // namespace granosim::detail

// Spatial sorting and the geometric criteria of a sample (paper section 2.2: fineness,
// volume fraction, cardinal number, isotropy).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <numbers>
#include <numeric>
#include <utility>

#include "core/sample/cell_grid.hpp"
#include "core/sample/sample.hpp"
#include "core/state/error.hpp"

namespace granosim {

namespace {

// Spreads the low 21 bits of v so that bit b lands at bit 3b.
std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | (v << 32)) & 0x1f00000000ffffULL;
  v = (v | (v << 16)) & 0x1f0000ff0000ffULL;
  v = (v | (v << 8)) & 0x100f00f00f00f00fULL;
  v = (v | (v << 4)) & 0x10c30c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

void sort_spatially(Sample& s) {
  const std::size_t n = s.size();
  GRANOSIM_CHECK(s.radius.size() == n, "radius and position arrays differ in size");
  if (n == 0) return;
  Vec3 lo = s.position[0], hi = s.position[0];
  for (const Vec3& p : s.position) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // One common scale for the three axes keeps the curve's cells cubic.
  const double extent = std::max((hi - lo).maxCoeff(), 1e-300);
  const double scale = static_cast<double>((1u << 21) - 1) / extent;
  std::vector<std::pair<std::uint64_t, Index>> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 q = (s.position[i] - lo) * scale;
    std::uint64_t code = 0;
    for (int a = 0; a < 3; ++a)
      code |= spread_bits(static_cast<std::uint64_t>(std::clamp(q[a], 0.0, 2097151.0))) << a;
    key[i] = {code, static_cast<Index>(i)};
  }
  std::sort(key.begin(), key.end());  // ties broken by the old index: deterministic

  std::vector<Index> new_of(n);
  std::vector<Vec3> position(n);
  std::vector<double> radius(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto old = static_cast<std::size_t>(key[k].second);
    new_of[old] = static_cast<Index>(k);
    position[k] = s.position[old];
    radius[k] = s.radius[old];
  }
  s.position = std::move(position);
  s.radius = std::move(radius);
  if (s.orientation.size() == n) {
    std::vector<Quat> orientation(n);
    for (std::size_t k = 0; k < n; ++k)
      orientation[k] = s.orientation[static_cast<std::size_t>(key[k].second)];
    s.orientation = std::move(orientation);
  }

  // Bonds: remap, put i < j (swapping the saved end data with the ends), sort.
  const bool refs = !s.beam_refs.empty();
  GRANOSIM_CHECK(!refs || s.beam_refs.size() == s.bonds.size(), "beam_refs and bonds differ");
  for (std::size_t b = 0; b < s.bonds.size(); ++b) {
    auto& bond = s.bonds[b];
    bond = {new_of[static_cast<std::size_t>(bond[0])], new_of[static_cast<std::size_t>(bond[1])]};
    if (bond[0] > bond[1]) {
      std::swap(bond[0], bond[1]);
      if (refs) {  // the ends trade places: the chord from the first to the second reverses
        BeamRef& r = s.beam_refs[b];
        std::swap(r.dir1, r.dir2);
        r.dir1 = -r.dir1;
        r.dir2 = -r.dir2;
        std::swap(r.perp1, r.perp2);
      }
    }
  }
  std::vector<std::size_t> order(s.bonds.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return s.bonds[a] != s.bonds[b] ? s.bonds[a] < s.bonds[b] : a < b;
  });
  std::vector<std::array<Index, 2>> bonds(s.bonds.size());
  for (std::size_t k = 0; k < order.size(); ++k) bonds[k] = s.bonds[order[k]];
  s.bonds = std::move(bonds);
  if (refs) {
    std::vector<BeamRef> beam_refs(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) beam_refs[k] = s.beam_refs[order[k]];
    s.beam_refs = std::move(beam_refs);
  }
}

std::vector<Vec3> beam_directions(const Sample& s) {
  std::vector<Vec3> dirs(s.bonds.size());
  for (std::size_t b = 0; b < s.bonds.size(); ++b) {
    const Vec3 d = s.position[static_cast<std::size_t>(s.bonds[b][1])] -
                   s.position[static_cast<std::size_t>(s.bonds[b][0])];
    const double len = d.norm();
    dirs[b] = len > 0.0 ? Vec3(d / len) : Vec3::Zero();
  }
  return dirs;
}

void compute_histograms(Sample& s) {
  SampleReport& r = s.report;
  r.radius_histogram.clear();
  r.direction_histogram.clear();
  r.direction_density_min = r.direction_density_max = 0.0;
  if (s.size() == 0) return;
  const auto [rmin, rmax] = std::minmax_element(s.radius.begin(), s.radius.end());
  const double width = *rmax - *rmin;
  const int bins = width > 0.0 ? kRadiusBins : 1;
  r.radius_histogram.assign(static_cast<std::size_t>(bins), 0);
  for (double ri : s.radius) {
    const int k = width > 0.0 ? static_cast<int>((ri - *rmin) / width * bins) : 0;
    ++r.radius_histogram[static_cast<std::size_t>(std::clamp(k, 0, bins - 1))];
  }
  r.direction_histogram.assign(static_cast<std::size_t>(kPolarBins * kAzimuthBins), 0);
  for (const Vec3& d : beam_directions(s)) {
    if (d.squaredNorm() == 0.0) continue;
    // Undirected: n and −n are one direction. On the equator (n_y = 0) the fold keeps the
    // half with n_z > 0 (or n_x > 0 on the x axis), so that a lattice's ±x beams share a bin.
    const bool flip =
        d.y() < 0.0 || (d.y() == 0.0 && (d.z() < 0.0 || (d.z() == 0.0 && d.x() < 0.0)));
    // + 0: a flipped zero component is −0, and atan2(−0, −0) = −180°: a −y beam would land
    // in another sector than a +y beam (on the pole the azimuth is taken as atan2(0, 0) = 0).
    const Vec3 n = (flip ? Vec3(-d) : d) + Vec3::Zero();
    const int band = std::min(static_cast<int>(n.y() * kPolarBins), kPolarBins - 1);
    const double az = (std::atan2(n.z(), n.x()) + std::numbers::pi) / (2.0 * std::numbers::pi);
    const int sector = std::min(static_cast<int>(az * kAzimuthBins), kAzimuthBins - 1);
    ++r.direction_histogram[static_cast<std::size_t>(band * kAzimuthBins + sector)];
  }
  if (!s.bonds.empty()) {
    const double expected =
        static_cast<double>(s.bonds.size()) / static_cast<double>(kPolarBins * kAzimuthBins);
    const auto [lo, hi] =
        std::minmax_element(r.direction_histogram.begin(), r.direction_histogram.end());
    r.direction_density_min = static_cast<double>(*lo) / expected;
    r.direction_density_max = static_cast<double>(*hi) / expected;
  }
}

void compute_report(Sample& s) {
  SampleReport& r = s.report;
  const std::size_t n = s.size();
  GRANOSIM_CHECK(s.radius.size() == n, "radius and position arrays differ in size");
  const std::int64_t dropped = r.dropped_edges;  // set by bond_delaunay, kept
  r = SampleReport{};
  r.dropped_edges = dropped;
  r.elements = static_cast<std::int64_t>(n);
  r.beams = static_cast<std::int64_t>(s.bonds.size());
  if (n == 0) return;

  // Radii and volume fraction. The volume fraction sets the element density (and so every
  // mass) of an assembled sample: this loop is kept as it was written (sum2 included), since
  // another form of it changes how the compiler fuses the sums, and a last-bit change of the
  // fraction changes the cracking runs' figures (the paper deck's P_f^max by 0.1 %, its cone
  // length by 6 %: the chaotic amplification of round-off in the cracking phase).
  double sum = 0.0, sum2 = 0.0, volume = 0.0;
  r.radius_min = s.radius[0];
  r.radius_max = s.radius[0];
  for (double ri : s.radius) {
    sum += ri;
    sum2 += ri * ri;
    volume += 4.0 / 3.0 * std::numbers::pi * ri * ri * ri;
    r.radius_min = std::min(r.radius_min, ri);
    r.radius_max = std::max(r.radius_max, ri);
  }
  const double dn = static_cast<double>(n);
  r.radius_mean = sum / dn;
  // Equal radii have no spread (sum2/n − mean² would leave round-off, 1e-13 of the radius).
  r.radius_std = r.radius_max == r.radius_min
                     ? 0.0
                     : std::sqrt(std::max(0.0, sum2 / dn - r.radius_mean * r.radius_mean));
  const double shape_volume = s.shape.volume();
  r.volume_fraction = shape_volume > 0.0 ? volume / shape_volume : 0.0;

  // Cardinal number (each beam counted at both ends) and fabric ⟨n⊗n⟩.
  std::vector<std::int64_t> degree(n, 0);
  Mat3 fabric = Mat3::Zero();
  for (const auto& bond : s.bonds) {
    ++degree[static_cast<std::size_t>(bond[0])];
    ++degree[static_cast<std::size_t>(bond[1])];
    const Vec3 d = s.position[static_cast<std::size_t>(bond[1])] -
                   s.position[static_cast<std::size_t>(bond[0])];
    const double len2 = d.squaredNorm();
    if (len2 > 0.0) fabric += d * d.transpose() / len2;
  }
  r.cardinal_mean = 2.0 * static_cast<double>(s.bonds.size()) / dn;
  r.cardinal_min = *std::min_element(degree.begin(), degree.end());
  r.cardinal_max = *std::max_element(degree.begin(), degree.end());
  r.cardinal_histogram.assign(static_cast<std::size_t>(r.cardinal_max) + 1, 0);
  for (std::int64_t k : degree) ++r.cardinal_histogram[static_cast<std::size_t>(k)];
  if (!s.bonds.empty()) {
    r.fabric = fabric / static_cast<double>(s.bonds.size());
    r.fabric_deviator = (r.fabric - Mat3::Identity() / 3.0).norm();
  }

  compute_histograms(s);

  // Overlaps of all touching pairs (bonded or not).
  const auto touching = detail::find_pairs(s.position, 2.0 * r.radius_max,
                                           [&](std::size_t i, std::size_t j, double d2) {
                                             const double reach = s.radius[i] + s.radius[j];
                                             return d2 < reach * reach;
                                           });
  double overlap_sum = 0.0;
  for (const auto& pair : touching) {
    const auto i = static_cast<std::size_t>(pair[0]), j = static_cast<std::size_t>(pair[1]);
    const double overlap = s.radius[i] + s.radius[j] - (s.position[i] - s.position[j]).norm();
    overlap_sum += overlap;
    r.max_overlap = std::max(r.max_overlap, overlap);
  }
  if (!touching.empty()) r.mean_overlap = overlap_sum / static_cast<double>(touching.size());

  // Surface elements: centre within one mean diameter of the shape boundary.
  if (shape_volume > 0.0) {
    std::size_t surface = 0;
    for (const Vec3& p : s.position) surface += s.shape.contains(p, 2.0 * r.radius_mean) ? 0 : 1;
    r.surface_fraction = static_cast<double>(surface) / dn;
  }
}

std::vector<std::string> criteria_misses(const SampleReport& r, double target_fraction) {
  std::vector<std::string> out;
  char buf[256];
  if (std::abs(r.volume_fraction - target_fraction) > kFractionTolerance) {
    std::snprintf(buf, sizeof buf, "volume fraction %.4f is not within %.2f of the target %.4f",
                  r.volume_fraction, kFractionTolerance, target_fraction);
    out.emplace_back(buf);
  }
  if (r.radius_mean > 0.0 && r.mean_overlap > kOverlapLimit * r.radius_mean) {
    std::snprintf(buf, sizeof buf,
                  "mean overlap %.2f %% of the mean radius is above %.1f %% (a sample this "
                  "small jams below the target fraction; more elements lower it)",
                  100.0 * r.mean_overlap / r.radius_mean, 100.0 * kOverlapLimit);
    out.emplace_back(buf);
  }
  // An element without a beam is no part of the bonded solid (it drifts free): a loose
  // packing under cutoff or Delaunay bonding leaves some (contact bonding ties each to its
  // nearest neighbour).
  if (!r.cardinal_histogram.empty() && r.cardinal_histogram[0] > 0) {
    std::snprintf(
        buf, sizeof buf, "%lld of %lld elements have no beam (not part of the bonded solid)",
        static_cast<long long>(r.cardinal_histogram[0]), static_cast<long long>(r.elements));
    out.emplace_back(buf);
  }
  return out;
}

}  // namespace granosim

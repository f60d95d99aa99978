// Regular lattices, explicit lists, the cutoff bonding and the build_sample dispatch
// (DESIGN.md 3.1).
#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>
#include <vector>

#include "core/sample/cell_grid.hpp"
#include "core/sample/sample.hpp"
#include "core/state/error.hpp"

namespace granosim {

namespace {

const char* shape_name(const ShapeSpec& shape) {
  return shape.kind == ShapeKind::box ? "box" : "cylinder";
}

// Lattice point (i, j, k) relative to the lattice origin, nearest-neighbour distance a.
// sc: the cubic grid a·(i, j, k). hcp: close-packed planes normal to y (layer k at height
// k·a·√(2/3)), each a triangular net in x–z (rows j along x, row pitch a·√3/2), layers
// stacked ABAB: odd layers sit over the centroids of the even layer's triangles.
Vec3 lattice_point(LatticeKind kind, double a, std::int64_t i, std::int64_t j, std::int64_t k) {
  const auto di = static_cast<double>(i), dj = static_cast<double>(j), dk = static_cast<double>(k);
  if (kind == LatticeKind::sc) return a * Vec3(di, dk, dj);
  const double odd_row = ((j % 2) + 2) % 2 == 1 ? 0.5 : 0.0;
  const bool odd_layer = ((k % 2) + 2) % 2 == 1;
  const double x = a * (di + odd_row + (odd_layer ? 0.5 : 0.0));
  const double y = a * std::sqrt(2.0 / 3.0) * dk;
  const double z = a * std::sqrt(3.0) / 2.0 * (dj + (odd_layer ? 1.0 / 3.0 : 0.0));
  return {x, y, z};
}

// Lattice steps along x (i), y (layer k) and z (row j).
Vec3 lattice_steps(LatticeKind kind, double a) {
  if (kind == LatticeKind::sc) return Vec3::Constant(a);
  return {a, a * std::sqrt(2.0 / 3.0), a * std::sqrt(3.0) / 2.0};
}

// The lattice's checks before it is built (shape, spacing, element count, memory).
void check_lattice(const SampleSpec& spec) {
  validate_shape(spec.shape);
  const ShapeSpec& shape = spec.shape;
  const double a = spec.spacing;
  std::ostringstream os;
  os.precision(6);
  if (!(a > 0.0) || !std::isfinite(a)) {
    os << "sample.spacing: lattice spacing must be positive, found " << a;
    throw UserError(os.str());
  }
  const double cell_volume =
      spec.lattice == LatticeKind::sc ? a * a * a : a * a * a / std::sqrt(2.0);
  const double estimate = shape.volume() / cell_volume;
  if (estimate > 2.0e8) {
    os << "sample.spacing: lattice spacing " << a << " m gives about " << estimate
       << " elements in the " << shape_name(shape) << ", more than the 2e8 supported";
    throw UserError(os.str());
  }
  detail::check_memory_for(estimate, "sample.spacing");
}

// The bonding parameters (a bad one should not wait for a packing).
void check_bonding(const SampleSpec& spec) {
  if (spec.source == SampleSource::list && !spec.list_beams.empty()) return;  // given beams
  std::ostringstream os;
  if (spec.bonding == BondingKind::cutoff &&
      !(spec.bond_cutoff > 0.0 && std::isfinite(spec.bond_cutoff))) {
    os << "sample.bond_cutoff: factor must be positive, found " << spec.bond_cutoff;
    throw UserError(os.str());
  }
  if (spec.bonding == BondingKind::delaunay &&
      !(spec.hull_edge_factor > 0.0 && std::isfinite(spec.hull_edge_factor))) {
    os << "sample.hull_edge_factor: factor must be positive, found " << spec.hull_edge_factor;
    throw UserError(os.str());
  }
}

}  // namespace

Sample build_lattice(const SampleSpec& spec) {
  check_lattice(spec);
  const ShapeSpec& shape = spec.shape;
  const double a = spec.spacing;
  const double r = 0.5 * a;

  // Origin: one lattice point at distance r from the lower faces (box), or on the axis at
  // x = r (cylinder); the kept set is centred afterwards.
  const Vec3 lo = shape.lower(), hi = shape.upper();
  const Vec3 origin =
      shape.kind == ShapeKind::box ? Vec3(lo + Vec3::Constant(r)) : Vec3(r, 0.0, 0.0);
  const Vec3 step = lattice_steps(spec.lattice, a);
  // Index ranges covering the bounding box, one spare row each side for the hcp offsets.
  std::array<std::int64_t, 3> first{}, last{};
  for (int d = 0; d < 3; ++d) {
    first[d] = static_cast<std::int64_t>(std::floor((lo[d] - origin[d]) / step[d])) - 1;
    last[d] = static_cast<std::int64_t>(std::ceil((hi[d] - origin[d]) / step[d])) + 1;
  }
  // A sphere touching a face exactly must count as inside despite rounding.
  const double margin = r * (1.0 - 1e-9);
  Sample s;
  s.shape = shape;
  Vec3 pmin = Vec3::Constant(1e300), pmax = Vec3::Constant(-1e300);
  for (std::int64_t k = first[1]; k <= last[1]; ++k)
    for (std::int64_t j = first[2]; j <= last[2]; ++j)
      for (std::int64_t i = first[0]; i <= last[0]; ++i) {
        const Vec3 p = origin + lattice_point(spec.lattice, a, i, j, k);
        if (!shape.contains(p, margin)) continue;
        s.position.push_back(p);
        pmin = pmin.cwiseMin(p);
        pmax = pmax.cwiseMax(p);
      }
  if (s.position.empty()) {
    std::ostringstream os;
    os.precision(6);
    os << "sample.spacing: lattice spacing " << a << " m is larger than the " << shape_name(shape)
       << " (smallest extent " << detail::shape_min_extent(shape) << " m): no element fits";
    throw UserError(os.str());
  }
  // Centre the lattice: equal gaps at opposite faces (box), along the axis (cylinder).
  Vec3 shift = 0.5 * ((lo + hi) - (pmin + pmax));
  if (shape.kind == ShapeKind::cylinder) shift.y() = shift.z() = 0.0;
  for (Vec3& p : s.position) p += shift;
  s.radius.assign(s.position.size(), r);
  return s;
}

Sample build_list(const SampleSpec& spec) {
  const std::size_t n = spec.list_positions.size();
  std::ostringstream os;
  os.precision(6);
  if (n == 0) throw UserError("sample.list.elements: a list sample needs at least one element");
  if (spec.list_radii.size() != n) {
    os << "sample.list.elements: " << spec.list_radii.size() << " radii given for " << n
       << " positions";
    throw UserError(os.str());
  }
  if (n > static_cast<std::size_t>(2e8))
    throw UserError("sample.list.elements: more than 2e8 elements are not supported");
  // The shape only serves the report (volume fraction, surface elements) and the groups;
  // it may be left out (all zero) for a list sample.
  const bool has_shape = spec.shape.kind == ShapeKind::cylinder || !spec.shape.size.isZero();
  if (has_shape) validate_shape(spec.shape);
  for (std::size_t i = 0; i < n; ++i) {
    if (!spec.list_positions[i].allFinite()) {
      os << "sample.list.elements: element " << i << " has a non-finite position "
         << detail::format_vec(spec.list_positions[i]);
      throw UserError(os.str());
    }
    const double ri = spec.list_radii[i];
    if (!(ri > 0.0) || !std::isfinite(ri)) {
      os << "sample.list.elements: element " << i << " radius must be positive, found " << ri;
      throw UserError(os.str());
    }
  }
  {
    // Two elements at one place have no beam direction between them, and no meaning.
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    const auto key = [&](std::size_t i) {
      const Vec3& p = spec.list_positions[i];
      return std::tuple(p.x(), p.y(), p.z(), i);
    };
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
    for (std::size_t k = 1; k < n; ++k) {
      const std::size_t a = order[k - 1], b = order[k];
      if (spec.list_positions[a] != spec.list_positions[b]) continue;
      os << "sample.list.elements: elements " << std::min(a, b) << " and " << std::max(a, b)
         << " are at the same position " << detail::format_vec(spec.list_positions[a]);
      throw UserError(os.str());
    }
  }
  Sample s;
  s.shape = spec.shape;
  s.position = spec.list_positions;
  s.radius = spec.list_radii;
  for (std::size_t b = 0; b < spec.list_beams.size(); ++b) {
    auto [i, j] = spec.list_beams[b];
    if (i < 0 || j < 0 || static_cast<std::size_t>(i) >= n || static_cast<std::size_t>(j) >= n ||
        i == j) {
      os << "sample.list.beams: beam " << b << " joins elements " << i << " and " << j
         << "; ends must be two distinct indices in [0, " << n << ")";
      throw UserError(os.str());
    }
    if (i > j) std::swap(i, j);
    s.bonds.push_back({i, j});
  }
  std::sort(s.bonds.begin(), s.bonds.end());
  const auto dup = std::adjacent_find(s.bonds.begin(), s.bonds.end());
  if (dup != s.bonds.end()) {
    os << "sample.list.beams: elements " << (*dup)[0] << " and " << (*dup)[1]
       << " are joined by more than one beam";
    throw UserError(os.str());
  }
  return s;
}

void bond_cutoff(Sample& s, double factor) {
  if (!(factor > 0.0) || !std::isfinite(factor)) {
    std::ostringstream os;
    os << "sample.bond_cutoff: factor must be positive, found " << factor;
    throw UserError(os.str());
  }
  const double range = factor * 2.0 * detail::max_of(s.radius);
  s.bonds = detail::find_pairs(s.position, range, [&](std::size_t i, std::size_t j, double d2) {
    const double reach = factor * (s.radius[i] + s.radius[j]);
    return d2 < reach * reach;
  });
  s.beam_refs.clear();
  s.report.dropped_edges = 0;
}

void check_sample_spec(const SampleSpec& spec) {
  check_bonding(spec);
  if (spec.source == SampleSource::lattice) check_lattice(spec);
  if (spec.source == SampleSource::random) detail::plan_random(spec);
  if (spec.source == SampleSource::list) build_list(spec);  // a deck's list: small and quick
}

Sample build_sample(const SampleSpec& spec) {
  // Bonding parameters first: a bad one should not wait for a packing.
  check_bonding(spec);
  const bool given_beams = spec.source == SampleSource::list && !spec.list_beams.empty();
  Sample s;
  switch (spec.source) {
    case SampleSource::lattice:
      s = build_lattice(spec);
      break;
    case SampleSource::random:
      s = build_random(spec);
      break;
    case SampleSource::list:
      s = build_list(spec);
      break;
    case SampleSource::file:
      GRANOSIM_CHECK(false, "build_sample called with source = file (io/ loads sample files)");
  }
  sort_spatially(s);
  // A list that names its beams keeps them; otherwise the bonding method makes them.
  if (!given_beams) {
    switch (spec.bonding) {
      case BondingKind::cutoff:
        bond_cutoff(s, spec.bond_cutoff);
        break;
      case BondingKind::contacts:
        bond_contacts(s, kContactTolerance);
        break;
      case BondingKind::delaunay:
        bond_delaunay(s, spec.hull_edge_factor);
        break;
    }
  }
  compute_report(s);
  return s;
}

}  // namespace granosim

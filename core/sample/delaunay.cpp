// Delaunay bonding (paper section 3, DESIGN.md 3.1): one beam per edge of the 3D Delaunay
// triangulation of the element centres. The only file that includes CGAL.
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_data_structure_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

#include "core/sample/sample.hpp"
#include "core/state/error.hpp"

namespace granosim {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<Index, Kernel>;
using DataStructure =
    CGAL::Triangulation_data_structure_3<VertexBase,
                                         CGAL::Delaunay_triangulation_cell_base_3<Kernel>>;
using Triangulation = CGAL::Delaunay_triangulation_3<Kernel, DataStructure>;
}  // namespace

// Exact predicates make the triangulation independent of rounding; CGAL's spatial sort of
// the (point, index) range is deterministic, so the edge set is reproducible. The convex hull
// adds long sliver edges at the surface: edges longer than hull_edge_factor × (r1 + r2) are
// dropped and counted in report.dropped_edges. Points at the same position are merged by
// CGAL: only the first such element gets beams.
//
// The default factor, 2.5, is the one that makes the elastic moduli independent of the
// element count (paper Fig. 4: parameters transferable between samples). Surface elements
// have fewer neighbours, so the skin of a sample is softer than its bulk and the skin's share
// falls as N^(-1/3); the surface edges kept by a larger factor stiffen the skin back.
// Tensile cylinders (decks/tensile_elastic.yaml, seeds 11 and 12, 10 000 → 40 000 elements):
// factor 1.5 gave E_M +2.6 % (72.3 → 74.2 GPa, the skin too soft), 2.0 +1.4 %, 2.5 −0.3 %,
// 3.0 −1.1 % (the skin too stiff). The cardinal number rises with it: 12.6 → 13.8 at 10 000
// elements, 13.0 → 14.0 at 80 000.
void bond_delaunay(Sample& s, double hull_edge_factor) {
  if (!(hull_edge_factor > 0.0) || !std::isfinite(hull_edge_factor)) {
    std::ostringstream os;
    os << "sample.hull_edge_factor: factor must be positive, found " << hull_edge_factor;
    throw UserError(os.str());
  }
  const std::size_t n = s.size();
  std::vector<std::pair<Kernel::Point_3, Index>> points;
  points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = s.position[i];
    points.emplace_back(Kernel::Point_3(p.x(), p.y(), p.z()), static_cast<Index>(i));
  }
  s.bonds.clear();
  s.beam_refs.clear();
  s.report.dropped_edges = 0;
  if (n < 2) return;
  const Triangulation dt(points.begin(), points.end());
  std::vector<std::array<Index, 2>> bonds;
  bonds.reserve(static_cast<std::size_t>(dt.number_of_finite_edges()));
  std::int64_t dropped = 0;
  for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
    Index i = e->first->vertex(e->second)->info();
    Index j = e->first->vertex(e->third)->info();
    if (i > j) std::swap(i, j);
    const auto ui = static_cast<std::size_t>(i), uj = static_cast<std::size_t>(j);
    const double reach = hull_edge_factor * (s.radius[ui] + s.radius[uj]);
    if ((s.position[uj] - s.position[ui]).squaredNorm() > reach * reach) {
      ++dropped;
      continue;
    }
    bonds.push_back({i, j});
  }
  std::sort(bonds.begin(), bonds.end());
  s.bonds = std::move(bonds);
  s.report.dropped_edges = dropped;
}

}  // namespace granosim

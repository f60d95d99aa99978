#include "core/model/rankine_criterion.hpp"

#include <algorithm>
#include <cmath>

#include "core/model/beam_law.hpp"
#include "core/state/error.hpp"

namespace granosim {

BeamInternalLoads internal_loads(const Vec3& n, const Vec3& force1, const Vec3& torque1,
                                 const Vec3& torque2) {
  const double mt = torque1.dot(n);
  return {force1.dot(n), mt * n - torque1, -torque2 - mt * n, mt};
}

RankineStress rankine_stress(const BeamInternalLoads& loads, double radius) {
  const Section sec = Section::of(radius);
  const double axial = loads.axial / sec.area;
  const double bending =
      radius * std::sqrt(std::max(loads.moment1.squaredNorm(), loads.moment2.squaredNorm())) /
      sec.inertia;
  const double torsion = radius * std::abs(loads.twist) / sec.polar;
  const double normal = axial + bending;
  const double eq = 0.5 * (normal + std::sqrt(normal * normal + 4.0 * torsion * torsion));
  BreakMode mode = BreakMode::axial;
  double largest = std::abs(axial);
  if (bending > largest) {
    mode = BreakMode::bending;
    largest = bending;
  }
  if (torsion > largest) mode = BreakMode::torsion;
  return {normal, torsion, eq, mode};
}

RankineCriterion::RankineCriterion(double threshold, std::size_t n_beams)
    : threshold_(threshold), equivalent_(n_beams, 0.0), breaks_(n_beams, 0) {
  GRANOSIM_CHECK(threshold > 0.0, "rankine threshold must be positive");
}

void RankineCriterion::after_forces(Simulation& sim) {
  const auto m = static_cast<std::int64_t>(sim.beams.size());
  GRANOSIM_CHECK(equivalent_.size() == sim.beams.size(), "rankine stage sized for other beams");
  const auto& bm = sim.beams;
  const auto& x = sim.el.position;
  const auto& keep = sim.unbreakable;
  const double thr = threshold_;
  // 1. σ_eq of every intact beam from the loads of this step (same state as the forces).
  int found = 0;
#pragma omp parallel for schedule(static) reduction(| : found)
  for (std::int64_t b = 0; b < m; ++b) {
    const auto u = static_cast<std::size_t>(b);
    breaks_[u] = 0;
    if (!bm.intact[u]) {
      equivalent_[u] = 0.0;
      continue;
    }
    const Vec3 d = x[static_cast<std::size_t>(bm.second[u])] - x[static_cast<std::size_t>(bm.first[u])];
    const Vec3 nrm = d / d.norm();
    const BeamEndLoads& ld = bm.load[u];
    const RankineStress s = rankine_stress(
        internal_loads(nrm, ld.force1, ld.torque1, ld.torque2), bm.ref[u].radius);
    equivalent_[u] = s.equivalent;
    // Both ends in groups with breakable: false: failure does not start there.
    if (s.equivalent >= thr && !(keep[static_cast<std::size_t>(bm.first[u])] &&
                                 keep[static_cast<std::size_t>(bm.second[u])])) {
      breaks_[u] = static_cast<std::uint8_t>(1 + static_cast<int>(s.mode));
      found = 1;
    }
  }
  if (!found) return;
  // 2. Break in increasing beam index.
  for (std::size_t u = 0; u < sim.beams.size(); ++u) {
    if (breaks_[u] == 0) continue;
    break_beam(sim, static_cast<Index>(u), static_cast<BreakMode>(breaks_[u] - 1), equivalent_[u]);
  }
}

}  // namespace granosim

#include "core/model/hydrostatic_criterion.hpp"

#include <algorithm>

#include "core/model/rankine_criterion.hpp"
#include "core/state/error.hpp"

namespace granosim {

namespace {

// Which load dominated beam b when it broke (the largest term of its Rankine stress, eq. 1:
// axial, bending or torsion), for the record: the hydrostatic criterion breaks every beam of
// a critical element whatever its load.
BreakMode dominant_load(const Simulation& sim, std::size_t b) {
  const auto& bm = sim.beams;
  const Vec3 d = sim.el.position[static_cast<std::size_t>(bm.second[b])] -
                 sim.el.position[static_cast<std::size_t>(bm.first[b])];
  const BeamEndLoads& ld = bm.load[b];
  return rankine_stress(internal_loads(d / d.norm(), ld.force1, ld.torque1, ld.torque2),
                        bm.ref[b].radius)
      .mode;
}

}  // namespace

HydrostaticCriterion::HydrostaticCriterion(double threshold, StressVolume volume)
    : threshold_(threshold), volume_(volume) {
  GRANOSIM_CHECK(threshold > 0.0, "hydrostatic threshold must be positive");
}

void HydrostaticCriterion::attached(Simulation& sim) { sim.compute_virial = true; }

void HydrostaticCriterion::after_forces(Simulation& sim) {
  const auto n = static_cast<std::int64_t>(sim.el.size());
  const double rho = sim.config.material.density;
  const double thr = threshold_;
  const StressVolume vol = volume_;
  const std::vector<double>& mass = sim.el.mass;
  const std::vector<double>& radius = sim.el.radius;
  std::vector<double>& ms = sim.mean_stress;
  GRANOSIM_CHECK(sim.compute_virial && sim.virial.size() == sim.el.size(),
                 "hydrostatic criterion: the force loop did not sum the virial");
  const std::vector<std::int64_t>& crit = sim.critical_step;
  const std::vector<std::uint8_t>& keep = sim.unbreakable;

  // 1. Mean stress of every element on this step's state (eq. 2, trace only: tr sym(r⊗f) =
  //    r·f), with the stages' contact loads (recorded only with failure.contact_loads):
  //    arm · force / Ω each, i.e. 2 arm · force in the units of the beam sum r·f / (2Ω).
  //    Nothing breaks in this pass, so the element order does not matter.
  for (const auto& c : sim.contact_loads)
    sim.virial[static_cast<std::size_t>(c.element)] += detail::contact_virial(c.arm, c.force);
  int found = 0;
#pragma omp parallel for schedule(static) reduction(| : found)
  for (std::int64_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const double s =
        sim.virial[u] * detail::inverse_six_volume(mass[u], radius[u], rho, vol);
    ms[u] = s;
    if (s >= thr && crit[u] < 0 && !keep[u]) found = 1;
  }
  if (!found) return;

  // 2. Break (eq. 4): new critical elements in increasing index, each with all its intact
  //    beams. A beam between two new critical elements is broken (and recorded) once.
  //    Elements of groups with breakable: false are never critical (their mean stress is
  //    still computed and written), but lose the beams of critical neighbours.
  const std::size_t first_new = log_.broken.size();
  for (std::size_t u = 0; u < sim.el.size(); ++u) {
    if (!(ms[u] >= thr) || sim.critical_step[u] >= 0 || keep[u]) continue;
    sim.critical_step[u] = sim.step;
    log_.critical.push_back(
        {sim.step, sim.time, sim.el.id[u], static_cast<Index>(u), sim.el.position[u], ms[u]});
    const auto& inc = sim.incidence;
    for (std::size_t k = inc.offset[u]; k < inc.offset[u + 1]; ++k) {
      const auto b = static_cast<std::size_t>(inc.beam[k]);
      if (!sim.beams.intact[b]) continue;
      // The larger mean stress of the two ends: independent of which end was visited first.
      const double s = std::max(ms[static_cast<std::size_t>(sim.beams.first[b])],
                                ms[static_cast<std::size_t>(sim.beams.second[b])]);
      break_beam(sim, inc.beam[k], dominant_load(sim, b), s);
    }
  }
  // This step's beam events in increasing beam index.
  std::sort(log_.broken.begin() + static_cast<std::ptrdiff_t>(first_new), log_.broken.end(),
            [](const BrokenBeamEvent& a, const BrokenBeamEvent& b) { return a.beam < b.beam; });
}

}  // namespace granosim

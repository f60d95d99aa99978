#include "core/model/failure.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "core/model/hydrostatic_criterion.hpp"
#include "core/model/rankine_criterion.hpp"
#include "core/state/error.hpp"

namespace granosim {

const char* to_string(BreakMode mode) {
  switch (mode) {
    case BreakMode::axial:
      return "axial";
    case BreakMode::bending: return "bending";
    case BreakMode::torsion: return "torsion";
  }
  return "?";
}

const char* to_string(CriterionKind kind) {
  switch (kind) {
    case CriterionKind::none: return "none";
    case CriterionKind::hydrostatic: return "hydrostatic";
    case CriterionKind::rankine: return "rankine";
  }
  return "?";
}

std::int64_t FailureLog::first_break_step() const {
  return broken.empty() ? -1 : broken.front().step;
}

double FailureLog::first_break_time() const {
  return broken.empty() ? std::numeric_limits<double>::quiet_NaN() : broken.front().time;
}

void FailureStage::break_beam(Simulation& sim, Index b, BreakMode mode, double stress) {
  const auto u = static_cast<std::size_t>(b);
  GRANOSIM_CHECK(sim.beams.intact[u], "breaking a beam that is already broken");
  const auto i = static_cast<std::size_t>(sim.beams.first[u]);
  const auto j = static_cast<std::size_t>(sim.beams.second[u]);
  sim.beams.intact[u] = 0;
  sim.broken_step[u] = sim.step;
  log_.broken.push_back({sim.step, sim.time, b, sim.el.id[i], sim.el.id[j],
                         0.5 * (sim.el.position[i] + sim.el.position[j]), criterion(), mode,
                         stress});
}

std::unique_ptr<FailureStage> make_failure_stage(const Simulation& sim) {
  const FailureSpec& f = sim.config.failure;
  switch (f.criterion) {
    case CriterionKind::none: return nullptr;
    case CriterionKind::hydrostatic:
      return std::make_unique<HydrostaticCriterion>(f.hydrostatic_threshold, f.volume);
    case CriterionKind::rankine:
      return std::make_unique<RankineCriterion>(f.rankine_threshold, sim.beams.size());
  }
  return nullptr;
}

double element_volume(const Simulation& sim, Index i, StressVolume volume) {
  const auto u = static_cast<std::size_t>(i);
  if (volume == StressVolume::fraction) return sim.el.mass[u] / sim.config.material.density;
  const double r = sim.el.radius[u];
  return 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

Mat3 element_stress(const Simulation& sim, Index i) {
  const auto u = static_cast<std::size_t>(i);
  const auto& inc = sim.incidence;
  const auto& bm = sim.beams;
  const auto& x = sim.el.position;
  Mat3 s = Mat3::Zero();
  for (std::size_t k = inc.offset[u]; k < inc.offset[u + 1]; ++k) {
    const auto b = static_cast<std::size_t>(inc.beam[k]);
    if (!bm.intact[b]) continue;
    // r_ij ⊗ f_ij is d_b ⊗ force1_b from either end (see detail::virial_trace).
    const Vec3 d = x[static_cast<std::size_t>(bm.second[b])] - x[static_cast<std::size_t>(bm.first[b])];
    const Mat3 rf = d * bm.load[b].force1.transpose();
    s += 0.5 * (rf + rf.transpose());
  }
  // Contact loads (Simulation::contact_loads): arm ⊗ force / Ω = 2 arm ⊗ force / (2Ω).
  for (const auto& c : sim.contact_loads) {
    if (c.element != i) continue;
    const Mat3 af = c.arm * c.force.transpose();
    s += af + af.transpose();
  }
  return s / (2.0 * element_volume(sim, i, sim.config.failure.volume));
}

void mean_stresses(const Simulation& sim, StressVolume volume, std::vector<double>& out) {
  const auto n = static_cast<std::int64_t>(sim.el.size());
  out.resize(sim.el.size());
  const double rho = sim.config.material.density;
  // The criterion's sums: the beams in incidence order, then the contact loads in their
  // order, then the volume (the same bits as sim.mean_stress).
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i)
    out[static_cast<std::size_t>(i)] = detail::virial_trace(sim, static_cast<std::size_t>(i));
  for (const auto& c : sim.contact_loads)
    out[static_cast<std::size_t>(c.element)] += detail::contact_virial(c.arm, c.force);
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    out[u] *= detail::inverse_six_volume(sim.el.mass[u], sim.el.radius[u], rho, volume);
  }
}

std::vector<double> mean_stresses(const Simulation& sim) {
  std::vector<double> out;
  mean_stresses(sim, sim.config.failure.volume, out);
  return out;
}

std::vector<std::string> critical_element_columns() {
  return {"step", "time_s", "element", "x_m", "y_m", "z_m", "mean_stress_Pa"};
}

std::vector<double> critical_element_row(const CriticalElementEvent& e) {
  return {static_cast<double>(e.step),
          e.time,
          static_cast<double>(e.element_id),
          e.position.x(),
          e.position.y(),
          e.position.z(),
          e.mean_stress};
}

std::vector<std::vector<double>> critical_element_rows(const FailureLog& log) {
  std::vector<std::vector<double>> rows;
  rows.reserve(log.critical.size());
  for (const auto& e : log.critical) rows.push_back(critical_element_row(e));
  return rows;
}

std::vector<std::string> broken_beam_columns() {
  return {"step", "time_s", "beam",      "element1", "element2", "x_m",
          "y_m",  "z_m",    "criterion", "mode",     "stress_Pa"};
}

std::vector<double> broken_beam_row(const BrokenBeamEvent& e) {
  return {static_cast<double>(e.step),
          e.time,
          static_cast<double>(e.beam),
          static_cast<double>(e.element1_id),
          static_cast<double>(e.element2_id),
          e.midpoint.x(),
          e.midpoint.y(),
          e.midpoint.z(),
          static_cast<double>(static_cast<int>(e.criterion)),
          static_cast<double>(static_cast<int>(e.mode)),
          e.stress};
}

std::vector<std::vector<double>> broken_beam_rows(const FailureLog& log) {
  std::vector<std::vector<double>> rows;
  rows.reserve(log.broken.size());
  for (const auto& e : log.broken) rows.push_back(broken_beam_row(e));
  return rows;
}

}  // namespace granosim

// Failure criteria: shared bookkeeping (event records), the element stress of paper eq. 2,
// and the factory that turns failure.criterion into a stage (DESIGN.md 3.4).
//
// Loop order (core/integrate/simulation.hpp): the criteria are `after_forces` stages. They
// read the loads of this step's force evaluation (beams.load) on the state
// they were computed from, and break beams (intact = 0). The element forces of this step
// already contain the loads of the beams broken now; those beams stop acting from the next
// force evaluation on.
#pragma once

#include <cstdint>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "core/integrate/simulation.hpp"
#include "core/model/beam_batch.hpp"
#include "core/state/config.hpp"
#include "core/state/types.hpp"

namespace granosim {

// Which load dominated a beam when it broke: the largest term of its Rankine stress (eq. 1),
// whichever criterion broke it (rankine: the beam itself; hydrostatic: one of its elements
// became critical). The numeric value is the `mode` column of broken_beams.csv (0 is
// unused: it meant "critical element" before the hydrostatic breaks were classified too;
// the criterion column tells which criterion broke the beam).
enum class BreakMode : std::uint8_t {
  axial = 1,    // |N/A| was the largest term (tension or compression)
  bending = 2,  // r·max(|M1|, |M2|)/I was the largest term
  torsion = 3,  // r|Mt|/J was the largest term
};
const char* to_string(BreakMode mode);
const char* to_string(CriterionKind kind);

// An element that reached the hydrostatic criterion (paper eq. 4).
struct CriticalElementEvent {
  std::int64_t step;
  double time;              // s
  std::int64_t element_id;  // stable id (Elements::id)
  Index element;            // array index
  Vec3 position;            // m, centre at the step it became critical
  double mean_stress;       // Pa, tr(σ_i)/3, tension positive
};

// A beam broken by a criterion.
struct BrokenBeamEvent {
  std::int64_t step;
  double time;                            // s
  Index beam;                             // beam index (beams are never reordered)
  std::int64_t element1_id, element2_id;  // stable ids of beam.first / beam.second
  Vec3 midpoint;                          // m, midpoint of the two centres
  CriterionKind criterion;
  BreakMode mode;
  // Pa: hydrostatic — the larger mean stress of the two ends; rankine — σ_eq of the beam.
  double stress;
};

// Events in the order they happened; within one step, increasing element / beam index.
struct FailureLog {
  std::vector<CriticalElementEvent> critical;
  std::vector<BrokenBeamEvent> broken;
  std::int64_t first_break_step() const;  // −1: nothing broke
  double first_break_time() const;        // s, NaN: nothing broke
};

// Base of the criterion stages: owns the event log and breaks beams consistently.
class FailureStage : public Stage {
 public:
  virtual CriterionKind criterion() const = 0;
  virtual double threshold() const = 0;  // Pa
  const FailureLog& log() const { return log_; }

 protected:
  // Break intact beam b now: intact = 0, sim.broken_step[b] = sim.step, append an event.
  void break_beam(Simulation& sim, Index b, BreakMode mode, double stress);
  FailureLog log_;
};

// The stage for sim.config.failure (nullptr for criterion none).
std::unique_ptr<FailureStage> make_failure_stage(const Simulation& sim);

// ---- element stress (paper eq. 2) -------------------------------------------------------

// Ω_i, m³. `fraction`: (4/3)π r_i³ / φ with φ the sample volume fraction. The element
// density is material.density / φ (core/scene/assemble), so φ = ρ (4/3)π r³ / m and
// Ω_i = m_i / ρ exactly: the cells tile the sample volume (Σ Ω_i = sample mass / ρ).
// For a simple cubic lattice of spacing a (φ = π/6) this is the cell volume a³.
// `sphere`: (4/3)π r_i³.
double element_volume(const Simulation& sim, Index i, StressVolume volume);

// σ_i = 1/(2Ω_i) Σ_j sym(r_ij ⊗ f_ij) over the intact beams of element i, r_ij = x_j − x_i,
// f_ij the force of beam ij on i (tension positive). Reads the loads of the last force
// evaluation (call sim.compute_forces() first) and Ω_i from sim.config.failure.volume. Pa.
// Plus sym(arm ⊗ force)/Ω_i for each of the element's contact loads of that evaluation
// (Simulation::contact_loads: recorded with the hydrostatic criterion and
// failure.contact_loads; none otherwise).
Mat3 element_stress(const Simulation& sim, Index i);

// tr(σ_i)/3 for every element into out (resized), without breaking anything; the same
// arithmetic as the hydrostatic stage, so the values are bit-identical. Pa. Parallel and
// thread-count independent. For observers: it only reads the state.
void mean_stresses(const Simulation& sim, StressVolume volume, std::vector<double>& out);
std::vector<double> mean_stresses(const Simulation& sim);  // with sim.config.failure.volume

// ---- event tables (written by io/runner as CSV) ------------------------------------------
// critical_elements.csv: step, time_s, element (id), x_m, y_m, z_m, mean_stress_Pa.
// broken_beams.csv: step, time_s, beam, element1, element2 (ids), x_m, y_m, z_m (midpoint),
//   criterion (1 hydrostatic, 2 rankine), mode (BreakMode), stress_Pa.
std::vector<std::string> critical_element_columns();
std::vector<double> critical_element_row(const CriticalElementEvent& e);
std::vector<std::vector<double>> critical_element_rows(const FailureLog& log);
std::vector<std::string> broken_beam_columns();
std::vector<double> broken_beam_row(const BrokenBeamEvent& e);
std::vector<std::vector<double>> broken_beam_rows(const FailureLog& log);

namespace detail {

// Σ_j r_ij · f_ij over the intact beams of element i (= tr Σ_j sym(r_ij ⊗ f_ij)), N·m.
// For either end of beam b, r ⊗ f = d_b ⊗ force1_b with d_b = x_second − x_first: both ends
// see the same dyad. Summed in the fixed incidence order (thread-count independent).
inline double virial_trace(const Simulation& sim, std::size_t i) {
  const auto& inc = sim.incidence;
  const auto& bm = sim.beams;
  const auto& x = sim.el.position;
  const Vec3 xi = x[i];
  double s = 0.0;
  for (std::size_t k = inc.offset[i]; k < inc.offset[i + 1]; ++k) {
    const auto b = static_cast<std::size_t>(inc.beam[k]);
    if (!bm.intact[b]) continue;
    // d_b from the other end only (same operands, same rounding as x_second − x_first).
    const Vec3 d = inc.side[k] == 0 ? Vec3(x[static_cast<std::size_t>(bm.second[b])] - xi)
                                    : Vec3(xi - x[static_cast<std::size_t>(bm.first[b])]);
    s += virial_term(d, bm.load[b].force1);
  }
  return s;
}

// A contact load's term in the units of virial_trace: tr(arm ⊗ force)/Ω = 2 arm · force/(2Ω).
inline double contact_virial(const Vec3& arm, const Vec3& force) { return 2.0 * arm.dot(force); }

// 1/(6Ω_i): tr(σ_i)/3 = virial_trace / (6Ω_i). ρ = material density (fraction volume).
inline double inverse_six_volume(double mass, double radius, double rho, StressVolume volume) {
  return volume == StressVolume::fraction
             ? rho / (6.0 * mass)
             : 1.0 / (8.0 * std::numbers::pi * radius * radius * radius);  // 6 · (4/3)π r³
}

}  // namespace detail

}  // namespace granosim

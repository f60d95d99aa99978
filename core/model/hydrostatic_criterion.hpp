// The hydrostatic failure criterion (paper section 4.2, eq. 2–4; DESIGN.md 3.4).
#pragma once

#include <string>

#include "core/model/failure.hpp"

namespace granosim {

// Every step, for every element i: σ_i = 1/(2Ω_i) Σ_j sym(r_ij ⊗ f_ij) (eq. 2) over its
// intact beams, plus sym(arm ⊗ force)/Ω_i for each load a stage applied at its surface
// (Simulation::contact_loads: the indenter's contacts and the supports' reactions, with
// failure.contact_loads), and sim.mean_stress[i] = tr(σ_i)/3 (Pa, tension positive). Then every
// element with tr(σ_i)/3 ≥ σ_f^hyd (eq. 4) that is not critical yet becomes critical
// (sim.critical_step[i] = step) and all its intact beams break.
//
// All elements are evaluated on the same state before anything breaks, so the result does
// not depend on the element order; the evaluation is one parallel pass over the incidence
// lists (fixed order, no allocation) and gives the same numbers for any thread count.
// The beams broken at step s still acted in step s's forces; they stop acting from the next
// force evaluation (see core/model/failure.hpp).
class HydrostaticCriterion : public FailureStage {
 public:
  HydrostaticCriterion(double threshold, StressVolume volume);
  std::string name() const override { return "hydrostatic"; }
  CriterionKind criterion() const override { return CriterionKind::hydrostatic; }
  double threshold() const override { return threshold_; }
  StressVolume volume() const { return volume_; }
  void attached(Simulation& sim) override;  // asks the force loop for the virial
  void after_forces(Simulation& sim) override;

 private:
  double threshold_;  // Pa, σ_f^hyd
  StressVolume volume_;
};

}  // namespace granosim

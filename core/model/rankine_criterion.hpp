// The Rankine beam failure criterion (paper section 4.1, eq. 1; DESIGN.md 3.4): the paper's
// "standard" criterion, kept for comparison with the hydrostatic one.
#pragma once

#include <string>
#include <vector>

#include "core/model/failure.hpp"

namespace granosim {

// Internal loads of a beam (DESIGN.md 3.2, step 4), world frame.
struct BeamInternalLoads {
  double axial;   // N, N > 0 in tension
  Vec3 moment1;   // N·m, M1 (⊥ n)
  Vec3 moment2;   // N·m, M2 (⊥ n)
  double twist;   // N·m, Mt
};

// Recover the internal loads from the end loads f1 = N n + F2 (F2 ⊥ n), T1 = −M1 + Mt n,
// T2 = −M2 − Mt n, with n the current unit chord: N = f1·n, Mt = T1·n, M1 = Mt n − T1,
// M2 = −T2 − Mt n.
BeamInternalLoads internal_loads(const Vec3& n, const Vec3& force1, const Vec3& torque1,
                                 const Vec3& torque2);

struct RankineStress {
  double normal;      // Pa, σ_max = N/A + r·max(|M1|, |M2|)/I (largest normal stress, tension +)
  double shear;       // Pa, τ_max = r|Mt|/J
  double equivalent;  // Pa, σ_eq = ½(σ_max + √(σ_max² + 4τ_max²))  (paper eq. 1)
  BreakMode mode;     // largest of |N/A| (axial: tension or compression), r·max|M|/I
                      // (bending), r|Mt|/J (torsion);
                      // ties go to the first in that order
};

// Stresses of a circular section of radius r (A = πr², I = πr⁴/4, J = πr⁴/2). A pure function.
RankineStress rankine_stress(const BeamInternalLoads& loads, double radius);

// Every step, every intact beam: σ_eq from the stored loads of this step's force evaluation;
// σ_eq ≥ σ_f breaks the beam. Evaluated on all beams before any breaks (order-independent),
// in parallel, then broken in increasing beam index. Broken beams still acted in this step's
// forces; they stop acting from the next force evaluation.
class RankineCriterion : public FailureStage {
 public:
  RankineCriterion(double threshold, std::size_t n_beams);
  std::string name() const override { return "rankine"; }
  CriterionKind criterion() const override { return CriterionKind::rankine; }
  double threshold() const override { return threshold_; }
  void after_forces(Simulation& sim) override;

  // σ_eq of every beam at the last evaluation (0 for beams already broken then), Pa.
  const std::vector<double>& equivalent_stress() const { return equivalent_; }

 private:
  double threshold_;  // Pa, σ_f
  std::vector<double> equivalent_;
  std::vector<std::uint8_t> breaks_;  // 0: keep; else 1 + BreakMode (scratch, per beam)
};

}  // namespace granosim

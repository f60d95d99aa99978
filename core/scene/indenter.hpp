// The spherical indenter (paper section 6.1; DESIGN.md 3.5): a rigid sphere moved at constant
// velocity along −y that pushes on the sample elements through the Hertz law
// (core/model/hertz.hpp), with the per-step measurements of section 6.3 and the stop rules
// "maximum travel" and "ruin".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/integrate/simulation.hpp"
#include "core/state/config.hpp"

namespace granosim {

// What the indenter measured on the latest force evaluation (all from the contacting
// elements only).
struct IndenterMeasures {
  double travel = 0.0;                  // m, indenter displacement since t = 0 (v t)
  double force = 0.0;                   // N, P = −Σ f_j·ŷ over the forces f_j on the elements
                                        // (eq. 9 with f_j the indenter's push; P > 0 indenting)
  Vec3 force_on_sample = Vec3::Zero();  // N, Σ f_j (the indenter receives the opposite)
  std::int64_t contacts = 0;            // elements overlapping the indenter
  double contact_radius_over = 0.0;     // m, max over contacts of (ρ_j + r_j), ρ_j the distance
                                        // of the centre from the indenter axis
  double contact_radius_under = 0.0;    // m, over-estimate minus the mean contact radius r_j
  double hertz_radius = 0.0;            // m, a = (3PR/(4E*))^{1/3} (eq. 8)
};

// One step of the indentation where the indenter load was recorded.
struct IndenterEvent {
  bool reached = false;
  std::int64_t step = -1;
  double force = 0.0;                // N
  double travel = 0.0;               // m
  double contact_radius_over = 0.0;  // m
};

class IndenterStage : public Stage {
 public:
  // Places the indenter above the top face: centre y = max_j (y_j + r_j) + R + gap, x and z at
  // the centre of the elements' bounding box. E* pairs the indenter with the macroscopic
  // material of config.material (eq. 6).
  IndenterStage(Simulation& sim, const IndenterSpec& spec);
  std::string name() const override { return "indenter"; }
  void prescribe(Simulation& sim) override;   // centre = start − v t ŷ
  void add_forces(Simulation& sim) override;  // Hertz force on every contacting element
  // Stops at stop.max_travel, or on ruin: stop.ruin_fraction > 0, the cone started to crack
  // (cone_failure) and P < ruin_fraction × peak P.
  bool wants_stop(const Simulation& sim, std::string& reason) override;
  // Travel / stop.max_travel (a run that ends on ruin stops before 1).
  double progress(const Simulation& sim) const override;

  const IndenterSpec& spec() const { return spec_; }
  const Vec3& centre() const { return centre_; }
  const Vec3& start() const { return start_; }
  double top_y() const { return top_y_; }               // m, top face at t = 0
  // m, half way between the top and bottom faces at t = 0. The cone region is the upper
  // half: elements whose initial centre lies at or above it (DESIGN.md 3.5; a block on its
  // support also cracks at the bottom face, a second crack system that is not the cone).
  double cone_floor_y() const { return cone_floor_y_; }
  double effective_modulus() const { return e_star_; }  // Pa, indenter–material E*
  double margin() const { return margin_; }             // m, neighbour-list skin
  const IndenterMeasures& measures() const { return m_; }
  const std::vector<Index>& candidates() const { return candidates_; }
  std::int64_t rebuilds() const { return rebuilds_; }

  // Largest load so far, and the loads of the paper's zones (section 6.5), evaluated every
  // step: P_f^min = load on the step where the cone starts to crack (the first failure in
  // the cone region, see cone_failure); P_f^max = the largest load at or after that step
  // (see core/measure/indentation.hpp for the rule).
  const IndenterEvent& peak() const { return peak_; }
  const IndenterEvent& crack_start() const { return crack_start_; }
  const IndenterEvent& peak_after_crack() const { return peak_after_crack_; }
  // True once the cone region has failed somewhere (cone_failure).
  bool cracked() const { return crack_start_.reached; }
  // Failure in the cone region on the current state: a critical element there (hydrostatic:
  // cracking starts at elements), or, without critical elements (rankine), a broken beam
  // with both ends there.
  bool cone_failure(const Simulation& sim) const;
  // Critical elements in the cone region now.
  std::int64_t cone_critical_count(const Simulation& sim) const;
  // Bring the crack bookkeeping (crack_start, peak_after_crack) up to the latest force
  // evaluation, whose failure flags are then final. Called by prescribe and wants_stop;
  // call it once more after a run so that the last step counts too. Idempotent.
  void sync(const Simulation& sim);

 private:
  void rebuild(const Simulation& sim);
  bool needs_rebuild(const Simulation& sim) const;
  IndenterEvent event_now() const;
  // Element i belongs to the cone region (initial centre at or above cone_floor_y).
  bool in_cone(const Simulation& sim, std::size_t i) const {
    return sim.position0[i].y() >= cone_floor_y_;
  }

  IndenterSpec spec_;
  double material_young_ = 0.0;
  double material_poisson_ = 0.0;
  double e_star_ = 0.0;
  double max_radius_ = 0.0;
  double margin_ = 0.0;
  double top_y_ = 0.0;
  double cone_floor_y_ = 0.0;
  Vec3 start_ = Vec3::Zero();
  Vec3 centre_ = Vec3::Zero();
  // Neighbour list: elements within R + r_j + margin of the centre at the last rebuild, in
  // increasing index. Rebuilt when the indenter or any element has moved by more than
  // margin/2 since then, so no element can reach contact unseen.
  std::vector<Index> candidates_;
  bool built_ = false;
  Vec3 centre_at_build_ = Vec3::Zero();
  std::vector<Vec3> position_at_build_;
  std::int64_t rebuilds_ = 0;

  IndenterMeasures m_;
  std::int64_t measured_step_ = -1;
  IndenterEvent peak_, crack_start_, peak_after_crack_;
  std::int64_t crack_checked_step_ = -1;
};

}  // namespace granosim

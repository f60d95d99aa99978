#include "core/scene/indenter.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include "core/model/hertz.hpp"
#include "core/scene/boundary.hpp"
#include "core/state/error.hpp"

namespace granosim {

IndenterStage::IndenterStage(Simulation& sim, const IndenterSpec& spec)
    : spec_(spec),
      material_young_(sim.config.material.young_modulus),
      material_poisson_(sim.config.material.poisson_ratio) {
  if (sim.el.size() == 0) throw UserError("indenter.enabled: the sample has no element");
  if (!(spec_.radius > 0.0)) throw UserError("indenter.radius: must be positive");
  // Eq. 6: the element side is the macroscopic material (silica), not the beams.
  e_star_ = hertz_effective_modulus(spec_.young_modulus, spec_.poisson_ratio, material_young_,
                                    material_poisson_);
  const Bounds bb = sphere_bounds(sim.el);
  max_radius_ = *std::max_element(sim.el.radius.begin(), sim.el.radius.end());
  // The contact law is sampled once per step: an indenter that moves a large part of an
  // element per step jumps over the contact (or through the sample) instead of loading it.
  const double r_min = *std::min_element(sim.el.radius.begin(), sim.el.radius.end());
  if (!(std::abs(spec_.velocity) * sim.dt <= 0.01 * r_min)) {
    std::ostringstream os;
    os << "indenter.velocity: " << spec_.velocity << " m/s moves the indenter "
       << std::abs(spec_.velocity) * sim.dt << " m per step (time step " << sim.dt
       << " s), more than 1 % of the smallest element radius (" << r_min
       << " m): the contacts would be skipped; lower the velocity or the time step";
    throw UserError(os.str());
  }
  // Skin of the neighbour list: two element diameters' worth of radius is plenty for the
  // slow indenter (it moves v dt per step) and costs a few extra candidates only.
  margin_ = 2.0 * max_radius_;
  top_y_ = bb.upper.y();
  cone_floor_y_ = 0.5 * (bb.upper.y() + bb.lower.y());
  const Vec3 mid = 0.5 * (bb.lower + bb.upper);
  start_ = Vec3(mid.x(), top_y_ + spec_.radius + spec_.gap, mid.z());
  centre_ = start_ - spec_.velocity * sim.time * Vec3::UnitY();
}

void IndenterStage::prescribe(Simulation& sim) {
  sync(sim);  // the previous step's failure flags are final now
  centre_ = start_ - spec_.velocity * sim.time * Vec3::UnitY();
}

bool IndenterStage::needs_rebuild(const Simulation& sim) const {
  if (!built_ || position_at_build_.size() != sim.el.size()) return true;
  const double half2 = 0.25 * margin_ * margin_;
  if ((centre_ - centre_at_build_).squaredNorm() > half2) return true;
  const auto n = static_cast<std::int64_t>(sim.el.size());
  double moved2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : moved2)
  for (std::int64_t i = 0; i < n; ++i)
    moved2 = std::max(moved2, (sim.el.position[i] - position_at_build_[i]).squaredNorm());
  return moved2 > half2;
}

// Candidates: |x_j − c| < R + r_j + margin. Between rebuilds the indenter and each element
// move by at most margin/2, so their distance shrinks by less than margin: every element that
// can overlap the indenter is in the list. Increasing index order (deterministic sums).
void IndenterStage::rebuild(const Simulation& sim) {
  candidates_.clear();
  const auto& el = sim.el;
  for (std::size_t j = 0; j < el.size(); ++j) {
    const double reach = spec_.radius + el.radius[j] + margin_;
    if ((el.position[j] - centre_).squaredNorm() < reach * reach)
      candidates_.push_back(static_cast<Index>(j));
  }
  centre_at_build_ = centre_;
  position_at_build_ = el.position;
  built_ = true;
  ++rebuilds_;
}

void IndenterStage::add_forces(Simulation& sim) {
  if (needs_rebuild(sim)) rebuild(sim);
  auto& el = sim.el;
  const double R = spec_.radius;
  IndenterMeasures m;
  m.travel = start_.y() - centre_.y();
  const bool record = sim.records_contact_loads();
  double radius_sum = 0.0;
  for (Index idx : candidates_) {
    const auto j = static_cast<std::size_t>(idx);
    const double r = el.radius[j];
    const HertzContact c =
        hertz_contact(centre_, R, el.position[j], r, e_star_, hertz_effective_radius(R, r));
    if (!(c.overlap > 0.0)) continue;
    // Central force through the element centre: no torque.
    el.force[j] += c.force_on_element;
    // For the element stress: applied at the element's surface point facing the indenter,
    // against the force (which points from the indenter centre through the element's).
    if (record) {
      const double fn = c.force_on_element.norm();
      if (fn > 0.0)
        sim.contact_loads.push_back({idx, (-r / fn) * c.force_on_element, c.force_on_element});
    }
    m.force_on_sample += c.force_on_element;
    ++m.contacts;
    const double dx = el.position[j].x() - centre_.x();
    const double dz = el.position[j].z() - centre_.z();
    m.contact_radius_over = std::max(m.contact_radius_over, std::hypot(dx, dz) + r);
    radius_sum += r;
  }
  // Eq. 9, with the sign that makes P > 0 when the indenter pushes the sample down.
  m.force = 0.0 - m.force_on_sample.y();  // 0.0 −: no "-0" rows before the first contact
  if (m.contacts > 0)
    m.contact_radius_under = m.contact_radius_over - radius_sum / static_cast<double>(m.contacts);
  m.hertz_radius = hertz_contact_radius(m.force, R, e_star_);  // eq. 8
  m_ = m;
  measured_step_ = sim.step;
  if (!peak_.reached || m_.force > peak_.force) peak_ = event_now();
}

IndenterEvent IndenterStage::event_now() const {
  return {true, measured_step_, m_.force, m_.travel, m_.contact_radius_over};
}

void IndenterStage::sync(const Simulation& sim) {
  if (measured_step_ < 0 || crack_checked_step_ == measured_step_) return;
  crack_checked_step_ = measured_step_;
  if (!crack_start_.reached) {
    if (!cone_failure(sim)) return;
    crack_start_ = event_now();
    peak_after_crack_ = crack_start_;
  } else if (m_.force > peak_after_crack_.force) {
    peak_after_crack_ = event_now();
  }
}

bool IndenterStage::cone_failure(const Simulation& sim) const {
  const auto& cs = sim.critical_step;
  bool any_critical = false;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    if (cs[i] < 0) continue;
    if (in_cone(sim, i)) return true;
    any_critical = true;
  }
  if (any_critical) return false;  // criterion with critical elements: none in the region
  const auto& intact = sim.beams.intact;
  if (intact.empty() || std::memchr(intact.data(), 0, intact.size()) == nullptr) return false;
  for (std::size_t b = 0; b < intact.size(); ++b) {
    if (intact[b]) continue;
    if (in_cone(sim, static_cast<std::size_t>(sim.beams.first[b])) &&
        in_cone(sim, static_cast<std::size_t>(sim.beams.second[b])))
      return true;
  }
  return false;
}

std::int64_t IndenterStage::cone_critical_count(const Simulation& sim) const {
  std::int64_t n = 0;
  for (std::size_t i = 0; i < sim.critical_step.size(); ++i)
    n += sim.critical_step[i] >= 0 && in_cone(sim, i);
  return n;
}

double IndenterStage::progress(const Simulation& sim) const {
  const double travel = start_.y() - centre_.y();
  const double max_travel = sim.config.stop.max_travel;
  return std::isfinite(max_travel) && max_travel > 0.0 ? travel / max_travel : -1.0;
}

bool IndenterStage::wants_stop(const Simulation& sim, std::string& reason) {
  sync(sim);
  const auto& stop = sim.config.stop;
  if (start_.y() - centre_.y() >= stop.max_travel) {
    reason = "max_travel";
    return true;
  }
  if (stop.ruin_fraction > 0.0 && cracked() && peak_.force > 0.0 &&
      m_.force < stop.ruin_fraction * peak_.force) {
    reason = "ruin";
    return true;
  }
  return false;
}

}  // namespace granosim

#include "core/scene/boundary.hpp"

#include <map>
#include <sstream>

#include "core/state/error.hpp"

namespace granosim {

Bounds sphere_bounds(const Elements& el) {
  Bounds b{Vec3::Constant(kInfinity), Vec3::Constant(-kInfinity)};
  for (std::size_t i = 0; i < el.size(); ++i) {
    b.lower = b.lower.cwiseMin(el.position[i] - Vec3::Constant(el.radius[i]));
    b.upper = b.upper.cwiseMax(el.position[i] + Vec3::Constant(el.radius[i]));
  }
  return b;
}

std::vector<Index> select_region(const Elements& el, const RegionSpec& r) {
  std::vector<Index> out;
  const Bounds bb = sphere_bounds(el);
  for (std::size_t i = 0; i < el.size(); ++i) {
    const Vec3& p = el.position[i];
    bool in = false;
    switch (r.kind) {
      case RegionKind::all:
        in = true;
        break;
      case RegionKind::face: {
        const int a = r.face_axis;
        const double d = r.face_side < 0 ? p[a] - bb.lower[a] : bb.upper[a] - p[a];
        in = d <= r.thickness;
        break;
      }
      case RegionKind::box:
        in = (p.array() >= r.min.array()).all() && (p.array() <= r.max.array()).all();
        break;
      case RegionKind::cylinder: {
        const Vec3 d = p - r.axis_point;
        in = (d - d.dot(r.axis) * r.axis).norm() <= r.radius;
        break;
      }
    }
    if (in) out.push_back(static_cast<Index>(i));
  }
  return out;
}

BoundaryStage::BoundaryStage(Simulation& sim, const std::vector<GroupSpec>& specs) {
  for (std::size_t k = 0; k < specs.size(); ++k) {
    const GroupSpec& s = specs[k];
    Group g;
    g.spec = s;
    g.members = select_region(sim.el, s.region);
    if (g.members.empty()) {
      throw UserError("boundary[" + std::to_string(k) + "] (group '" + s.name +
                      "'): its region selects no element of this sample (check region, face, "
                      "thickness, min/max)");
    }
    for (Index i : g.members) {
      g.centroid0 += sim.el.position[static_cast<std::size_t>(i)];
      if (!s.breakable) sim.unbreakable[static_cast<std::size_t>(i)] = 1;
    }
    g.centroid0 /= static_cast<double>(g.members.size());
    groups_.push_back(std::move(g));
  }
  orientation0_ = sim.el.orientation;
  released_.assign(groups_.size(), false);
  find_supports(sim.el.size());
  hold(sim);
  // A moving group that shares elements with another group: there the motion is imposed
  // (the later group's, when both move) and the other group's constraints do nothing. Fixed
  // groups may share elements (their constraints add, e.g. at an edge of two faces).
  std::vector<int> owner(sim.el.size(), -1);
  for (std::size_t k = 0; k < groups_.size(); ++k) {
    std::map<int, std::size_t> shared;  // earlier group → elements in common
    for (Index i : groups_[k].members) {
      int& o = owner[static_cast<std::size_t>(i)];
      if (o >= 0) ++shared[o];
      o = static_cast<int>(k);
    }
    for (const auto& [j, count] : shared) {
      const Group& a = groups_[static_cast<std::size_t>(j)];
      const Group& b = groups_[k];
      if (!a.prescribed() && !b.prescribed()) continue;
      const Group& moving = b.prescribed() ? b : a;
      warnings_.push_back("boundary groups '" + a.spec.name + "' and '" + b.spec.name + "' share " +
                          std::to_string(count) + " elements: there '" + moving.spec.name +
                          "' imposes its motion" +
                          (a.prescribed() && b.prescribed() ? " (the later group's)" : "") +
                          " and the other's constraints are overridden");
    }
  }
}

const Group* BoundaryStage::find(const std::string& name) const {
  for (const auto& g : groups_)
    if (g.spec.name == name) return &g;
  return nullptr;
}

// The members of the active face groups, with their face's outward normal (the first such
// group of an element).
void BoundaryStage::find_supports(std::size_t elements) {
  supported_.clear();
  std::vector<char> seen(elements, 0);
  for (std::size_t k = 0; k < groups_.size(); ++k) {
    const auto& g = groups_[k];
    if (released_[k] || g.spec.region.kind != RegionKind::face) continue;
    Vec3 n = Vec3::Zero();
    n[g.spec.region.face_axis] = g.spec.region.face_side < 0 ? -1.0 : 1.0;
    for (Index i : g.members) {
      auto& s = seen[static_cast<std::size_t>(i)];
      if (!s) supported_.emplace_back(i, n);
      s = 1;
    }
  }
}

// The groups still active, in deck order (later groups add their constraints to earlier
// ones).
void BoundaryStage::hold(Simulation& sim) const {
  for (std::size_t k = 0; k < groups_.size(); ++k) {
    if (released_[k]) continue;
    const auto& g = groups_[k];
    std::uint8_t mask = 0;
    if (g.prescribed()) {
      mask = Simulation::kFixAll;
    } else {
      for (int c = 0; c < 3; ++c) {
        if (g.spec.fix_translation[c]) mask |= static_cast<std::uint8_t>(1u << c);
        if (g.spec.fix_rotation[c]) mask |= static_cast<std::uint8_t>(8u << c);
      }
    }
    for (Index i : g.members) {
      auto& m = sim.fixed[static_cast<std::size_t>(i)];
      m = static_cast<std::uint8_t>(m | mask);
      if (mask & 0x07) {
        for (int c = 0; c < 3; ++c)
          if (mask & (1u << c)) sim.el.velocity[static_cast<std::size_t>(i)][c] = 0.0;
      }
    }
  }
}

void BoundaryStage::prescribe(Simulation& sim) {
  bool changed = false;
  for (std::size_t k = 0; k < groups_.size(); ++k) {
    if (!released_[k] && sim.time >= groups_[k].spec.release_time) {
      released_[k] = true;
      changed = true;
    }
  }
  if (changed) {
    find_supports(sim.el.size());
    sim.rebuild_fixed();  // the other stages' masks (a mechanical test's grips) stay
  }

  const double t = sim.time;
  for (std::size_t k = 0; k < groups_.size(); ++k) {
    const auto& g = groups_[k];
    if (released_[k] || !g.prescribed()) continue;
    const Vec3 v = g.spec.has_velocity ? g.spec.velocity : Vec3::Zero();
    const Vec3 w = g.spec.has_rotation ? Vec3(g.spec.angular_rate * g.spec.rotation_axis)
                                       : Vec3::Zero();
    const Vec3 centre = g.centroid0 + v * t;
    const Quat R(Eigen::AngleAxisd(g.spec.angular_rate * t, g.spec.rotation_axis));
    for (Index idx : g.members) {
      const auto i = static_cast<std::size_t>(idx);
      // Rigid motion of the group: x(t) = c0 + v t + R(t)(x0 − c0).
      const Vec3 rel = R * (sim.position0[i] - g.centroid0);
      sim.el.position[i] = centre + rel;
      sim.el.velocity[i] = v + w.cross(rel);
      sim.el.orientation[i] = (R * orientation0_[i]).normalized();
      sim.el.angular_velocity[i] = w;
    }
  }
}

void BoundaryStage::after_forces(Simulation& sim) {
  if (!sim.records_contact_loads()) return;
  for (const auto& [idx, n] : supported_) {
    const auto i = static_cast<std::size_t>(idx);
    const std::uint8_t mask = sim.fixed[i];
    if (!(mask & 0x07)) continue;
    Vec3 reaction = Vec3::Zero();
    for (int c = 0; c < 3; ++c)
      if (mask & (1u << c)) reaction[c] = -sim.el.force[i][c];
    if (!reaction.isZero()) sim.contact_loads.push_back({idx, sim.el.radius[i] * n, reaction});
  }
}

void BoundaryStage::add_forces(Simulation& sim) {
  for (std::size_t k = 0; k < groups_.size(); ++k) {
    const auto& g = groups_[k];
    if (released_[k] || g.spec.force.isZero()) continue;
    const Vec3 share = g.spec.force / static_cast<double>(g.members.size());
    for (Index i : g.members) sim.el.force[static_cast<std::size_t>(i)] += share;
  }
}

}  // namespace granosim

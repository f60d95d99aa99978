// Boundary conditions on element groups chosen by region (DESIGN.md 3.6, issue "core").
#pragma once

#include <string>
#include <vector>

#include "core/integrate/simulation.hpp"
#include "core/state/config.hpp"

namespace granosim {

// Bounding box of the element spheres (centre ± radius).
struct Bounds {
  Vec3 lower, upper;
};
Bounds sphere_bounds(const Elements& el);

// Elements whose centre lies in the region: `face` = slab of the given thickness inside the
// bounding-box face; `box` = centre in [min, max]; `cylinder` = distance to the axis ≤ radius.
std::vector<Index> select_region(const Elements& el, const RegionSpec& region);

struct Group {
  GroupSpec spec;
  std::vector<Index> members;
  Vec3 centroid0 = Vec3::Zero();  // m, mean member position at t = 0
  bool prescribed() const { return spec.has_velocity || spec.has_rotation; }
};

// Applies every group: fixed components (velocity held at zero), prescribed rigid motion
// (translation at `velocity` plus rotation at `angular_rate` about `rotation_axis` through
// the moving centroid; positions, orientations and velocities set exactly each step),
// external forces spread evenly over the members, and release at `release_time`.
class BoundaryStage : public Stage {
 public:
  BoundaryStage(Simulation& sim, const std::vector<GroupSpec>& specs);
  std::string name() const override { return "boundary"; }
  void prescribe(Simulation& sim) override;
  void add_forces(Simulation& sim) override;
  // The reactions of the held translation components of face groups, for the element stress
  // (Simulation::contact_loads): R = −F on those components (a held component does not
  // accelerate), applied where the element meets the face's support, r_i n̂ from its centre
  // (n̂ the face's outward normal). Only the face regions have a support plane; the other
  // regions' reactions are not recorded.
  void after_forces(Simulation& sim) override;
  // The fixed components of the active groups (all of a prescribed group's); their
  // velocities are zeroed.
  void hold(Simulation& sim) const override;

  const std::vector<Group>& groups() const { return groups_; }
  // Groups in conflict (a moving group sharing elements with another), for the run to warn
  // about; one sentence each.
  const std::vector<std::string>& warnings() const { return warnings_; }
  const Group* find(const std::string& name) const;

 private:
  void find_supports(std::size_t elements);
  std::vector<Group> groups_;
  std::vector<std::string> warnings_;
  // Members of the active face groups with their face's outward normal (the first such group
  // of an element), rebuilt with the masks.
  std::vector<std::pair<Index, Vec3>> supported_;
  std::vector<Quat> orientation0_;
  bool released_all_ = false;
  std::vector<bool> released_;
};

}  // namespace granosim

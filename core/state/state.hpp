// Element and beam arrays (struct of arrays, STYLE.md "State as arrays, identity stable").
#pragma once

#include <cstddef>
#include <vector>

#include "core/state/huge_pages.hpp"
#include "core/state/types.hpp"

namespace granosim {

// Discrete elements (spheres). Index i is the position in the arrays; id[i] is the stable
// identity given at sample creation, kept so outputs can be compared across runs.
struct Elements {
  std::vector<Vec3> position;          // m
  std::vector<Vec3> velocity;          // m/s
  std::vector<Quat> orientation;       // body -> world rotation, unit quaternion
  std::vector<Vec3> angular_velocity;  // rad/s, world frame
  std::vector<Vec3> force;             // N, world frame, sum of all interactions
  std::vector<Vec3> torque;            // N·m, world frame
  std::vector<double> radius;          // m
  std::vector<double> mass;            // kg
  std::vector<double> inertia;         // kg·m², isotropic sphere: 2/5 m r²
  std::vector<std::int64_t> id;        // stable identity

  std::size_t size() const { return position.size(); }
  void resize(std::size_t n);
};

// Reference data of one beam at creation (DESIGN.md 3.2), stored per beam.
struct BeamRef {
  double length0;  // m, centre distance at creation
  double radius;   // m, beam section radius
  Vec3 dir1;       // n0 in the body frame of element 1
  Vec3 dir2;       // n0 in the body frame of element 2
  Vec3 perp1;      // t0 (unit, ⊥ n0) in the body frame of element 1
  Vec3 perp2;      // t0 in the body frame of element 2
};

// Cohesive beams. A broken beam is flagged (intact = 0), never erased mid-run.
// first < second is not required; the pair order is fixed at creation.
struct BeamEndLoads {
  Vec3 force1;   // N, force on element 1 (element 2 gets -force1)
  Vec3 torque1;  // N·m, torque on element 1
  Vec3 torque2;  // N·m, torque on element 2
  static BeamEndLoads zero() { return {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()}; }
};
static_assert(sizeof(BeamEndLoads) == 9 * sizeof(double), "loads are read as 9 packed doubles");

struct Beams {
  std::vector<Index> first;
  std::vector<Index> second;
  std::vector<BeamRef> ref;
  std::vector<std::uint8_t> intact;
  // Loads of the last force evaluation (zero for broken beams), world frame, one record per
  // beam: the gather reads an end's force and torque from one place (one cache line, mostly).
  // On huge pages: written in beam order, read at scattered beam indices by the gather.
  HugeVector<BeamEndLoads> load;

  std::size_t size() const { return first.size(); }
  std::size_t intact_count() const;
  void resize(std::size_t n);
};

// For each element, the beams it belongs to, in increasing beam index (CSR layout).
// Gathering per element in this fixed order makes force sums independent of threads.
struct Incidence {
  std::vector<std::size_t> offset;  // size n_elements + 1
  HugeVector<Index> beam;           // beam index
  HugeVector<std::uint8_t> side;    // 0: element is beam.first, 1: beam.second

  static Incidence build(std::size_t n_elements, const Beams& beams);
};

// Build the reference data of a beam between elements a and b in their current state
// (stress-free at creation). t0 is a deterministic unit vector perpendicular to n0.
BeamRef make_beam_ref(const Elements& el, Index a, Index b, double radius_ratio);

}  // namespace granosim

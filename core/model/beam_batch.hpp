// The beam law of beam_law.hpp for many beams at once, laid out for SIMD (the force loop).
//
// beam_loads() is the reference: readable, one beam, every internal quantity. This file
// evaluates the same equations (DESIGN.md 3.2, steps 1–5) on blocks of kLanes beams whose
// reference data are stored lane by lane (array of structs of arrays), so that the compiler
// turns the per-lane loop into vector instructions. The small-angle series of beam_loads()
// is the vector path; a beam whose end rotation or twist leaves the series range (above
// 0.01 rad) is recomputed by beam_loads() itself, so results agree with the reference to
// round-off for every angle (tests/test_beam.cpp checks it).
#pragma once

#include <cstdint>
#include <vector>

#include "core/model/beam_law.hpp"
#include "core/state/state.hpp"

namespace granosim {

// Position and body→world rotation of one element, refreshed once per step: the rotation as
// its unit quaternion (w, x, y, z), so that a pose is 8 doubles, one 64-byte cache line (the
// force loop reads the poses of a block's second ends from all over the element array).
struct alignas(64) ElementPose {
  double x[3];
  double q[4];  // w, x, y, z
  double pad;
};

class BeamBatch {
 public:
  static constexpr int kLanes = 8;

  // Reference data in the world frame of the reference state (the state the beams were
  // created in, stress-free): there both ends see the same chord n0 and perpendicular t0
  // (DESIGN.md 3.2: dir_k = R_k0ᵀ n0, perp_k = R_k0ᵀ t0), so one copy per beam suffices and
  // the element rotation used is R_k R_k0ᵀ. The section stiffnesses 1/L0, EA, 2EI/L0 and GJ
  // are formed once, at construction, with the operations the kernel used to repeat every
  // step (pure products in the same order: the same bits). 104 bytes per beam.
  struct alignas(64) Block {
    double length0[kLanes];
    double radius[kLanes];
    double inv_length0[kLanes];  // 1/L0
    double axial[kLanes];        // EA = Eπ r²
    double bending[kLanes];      // 2EI/L0 = ½Eπ r⁴/L0
    double torsion[kLanes];      // GJ = ½Gπ r⁴ (Mt = GJ ψ/L0)
    double n0[3][kLanes];
    double t0[3][kLanes];
    Index first[kLanes];
    Index second[kLanes];
  };

  BeamBatch() = default;
  // Packs the reference data of every beam; `orientation` is the elements' orientation in
  // the state the beams' reference data refer to (the initial state); `mat` the material
  // evaluate_blocks() will be called with. Throws an internal error if a beam's two ends
  // disagree on n0 or t0 there (a beam not created stress-free).
  BeamBatch(const Beams& beams, const std::vector<Quat>& orientation, const BeamMaterial& mat);

  // Pose of every element for evaluate_blocks(): position and R_k R_k0ᵀ. Work-shared: call inside
  // an OpenMP parallel region.
  void poses(const Elements& el, HugeVector<ElementPose>& pose) const;

  // Loads of the beams of blocks [k0, k1) from the element poses, on the calling thread:
  // beams.load (force1, torque1, torque2), zero for broken beams; with `virial`, also
  // virial[b] = d_b · force1 (d_b = x_second − x_first), 0 for broken beams.
  void evaluate_blocks(std::size_t k0, std::size_t k1, const HugeVector<ElementPose>& pose,
                       Beams& beams, const BeamMaterial& mat, double* virial = nullptr) const;
  std::size_t block_count() const { return blocks_.size(); }

 private:
  HugeVector<Block> blocks_;  // beams [kLanes·k, kLanes·(k+1)); the last may be partial
  std::size_t n_beams_ = 0;
  std::vector<Quat> inverse0_;  // R_k0ᵀ as quaternions; empty when every R_k0 = I
  BeamMaterial material_;       // the one the blocks' stiffnesses were formed with
};

// d · f as the force loop forms the virial term of a beam (d = x_second − x_first, f =
// force1): (d_x f_x + d_y f_y) + d_z f_z, the z term fused on FMA machines. One definition for
// the force loop and detail::virial_trace, so that both agree in every build.
double virial_term(const Vec3& d, const Vec3& f);

// Pose of element i from its position and orientation.
inline ElementPose pose_of(const Vec3& x, const Quat& q) {
  ElementPose p;
  for (int k = 0; k < 3; ++k) p.x[k] = x[k];
  p.q[0] = q.w();
  p.q[1] = q.x();
  p.q[2] = q.y();
  p.q[3] = q.z();
  p.pad = 0.0;
  return p;
}

}  // namespace granosim

// Tensile, bending and torsion tests on a cylinder along x (DESIGN.md 3.6, paper sections
// 2.2 and 5). Grips: the element centres within grip_thickness of each end.
//   tensile  grips displaced apart along x (x prescribed, free laterally and in rotation:
//            uniaxial stress without clamping end effects);
//   bending  grips rotated in opposite senses about z through their centroids (clamped);
//   torsion  grips rotated in opposite senses about x (clamped).
// Bending and torsion grips are rigid bodies whose rotation is imposed and whose axial
// position is free (no applied axial force): pure bending and free-end torsion. Without
// this freedom a cracked section carries the moment by arching against the fixed grips and
// the load keeps rising after the crack.
// The load parameter λ is a nominal strain: tensile ε = Δsep/sep0; bending surface strain
// κR with κ = relative grip rotation / sep0; torsion surface shear strain γ = φR/sep0.
// Two drivers: `relaxation` (λ raised by increments, each relaxed to equilibrium by the
// damped time loop: cheap for elastic measurements) and `loading` (λ = rate × t, starting
// from the velocity field of the imposed deformation rate, so no start-up shock wave runs
// through the sample). Failure: the stress falls below stop_drop × peak once a beam has
// broken (dynamic oscillations before any damage never end a test).
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "core/integrate/simulation.hpp"
#include "core/state/config.hpp"

namespace granosim {

struct TestRecord {
  std::int64_t step = 0;
  double time = 0.0;            // s
  double strain = 0.0;          // nominal strain λ
  double load = 0.0;            // N (tensile force) or N·m (bending / torsion moment)
  double imbalance = 0.0;       // |load at the right grip − load at the left grip| / 2
  double stress = 0.0;          // Pa: F/(πR²), M R/I, 2T/(πR³)
  double lateral_strain = 0.0;  // tensile: mean Δρ/ρ0 of the middle lateral surface
  bool converged = true;        // relaxation: equilibrium reached within the step budget
};

struct TestResult {
  TestKind kind = TestKind::none;
  double young_modulus = 0.0;  // Pa, slope of stress against strain (tensile)
  double poisson_ratio = 0.0;  // −lateral/axial strain (tensile)
  double modulus = 0.0;        // Pa, stress/strain slope of any test (E for bending, G for torsion)
  double peak_stress = 0.0;    // Pa, failure stress
  double peak_strain = 0.0;
  bool failed = false;         // the stress dropped below stop_drop × peak
  std::int64_t unconverged = 0;  // increments that did not reach equilibrium
  std::int64_t records = 0;      // run_mechanical_test: the test's records
  std::string stop_reason;       // run_mechanical_test: why the run stopped
};

class MechanicalTestStage : public Stage {
 public:
  MechanicalTestStage(Simulation& sim, const TestSpec& spec, double cylinder_radius);
  std::string name() const override { return "mechanical_test"; }
  void prescribe(Simulation& sim) override;
  void after_forces(Simulation& sim) override;
  void constrain(Simulation& sim) override;
  void hold(Simulation& sim) const override;  // the grips' fixed-DOF masks
  bool wants_stop(const Simulation& sim, std::string& reason) override;
  // Share of test.max_strain reached (and of test.increments done, relaxation).
  double progress(const Simulation& sim) const override;

  const std::vector<TestRecord>& records() const { return records_; }
  TestResult result() const;
  const std::vector<Index>& left() const { return left_; }
  const std::vector<Index>& right() const { return right_; }
  double separation0() const { return sep0_; }

  // The generalised load on each grip from the rest of the sample (N or N·m), > 0 in the
  // test's positive sense (tension, positive bending/twist).
  double grip_load(const Simulation& sim, bool right_grip) const;

 private:
  // The nominal strain never passes test.max_strain: the increment (or loading step) that
  // would cross it ends on it, and the test stops there.
  double capped(double lambda) const { return std::min(lambda, spec_.max_strain); }
  bool at_max_strain() const { return lambda_ >= spec_.max_strain - 1e-15; }
  void set_strain(Simulation& sim, double lambda, bool affine_guess);
  TestRecord measure(const Simulation& sim) const;
  double grip_angle(double lambda) const;  // rotation of the right grip (left: opposite)
  void start_loading(Simulation& sim);     // initial velocity field of the loading
  void set_tensile_grip_velocity(Simulation& sim) const;
  bool cracked(const Simulation& sim);      // a beam has broken (cached once true)

  TestSpec spec_;
  double radius_;  // m, nominal cylinder radius R
  std::vector<Index> left_, right_, lateral_;
  std::vector<double> rho0_;  // radial distance of the lateral elements at t = 0
  Vec3 cl0_, cr0_;            // grip centroids at t = 0
  double sep0_ = 0.0;         // m
  double x_mid_ = 0.0;
  std::vector<Quat> q0_;
  // Bending/torsion: free axial translation of each grip (rigid body of mass grip_mass_).
  double offset_[2] = {0.0, 0.0};    // m, axial displacement of the left / right grip
  double velocity_[2] = {0.0, 0.0};  // m/s
  double grip_mass_[2] = {0.0, 0.0}; // kg
  bool cracked_ = false;
  double lambda_ = 0.0;
  std::int64_t increment_ = 0;
  std::int64_t increment_start_ = 0;
  double last_load_ = 0.0;
  bool pending_increment_ = false;
  bool done_ = false;
  std::string done_reason_;
  std::vector<TestRecord> records_;
  double peak_ = 0.0;
  std::int64_t unconverged_ = 0;
};

// Run a mechanical test on a sample with the configuration's test, beam and failure
// settings, without outputs (calibration, sweeps, tests). Throws UserError if the config has
// no test, NumericalError on a blow-up.
struct Sample;
TestResult run_mechanical_test(const Sample& sample, const RunConfig& config,
                               std::vector<TestRecord>* records = nullptr);

}  // namespace granosim

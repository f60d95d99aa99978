#include "core/scene/mechanical_test.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "core/sample/sample.hpp"
#include "core/scene/assemble.hpp"
#include "core/scene/boundary.hpp"
#include "core/scene/scene.hpp"
#include "core/state/error.hpp"

namespace granosim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Vec3 centroid(const Elements& el, const std::vector<Index>& idx) {
  Vec3 c = Vec3::Zero();
  for (Index i : idx) c += el.position[static_cast<std::size_t>(i)];
  return c / static_cast<double>(idx.size());
}

}  // namespace

MechanicalTestStage::MechanicalTestStage(Simulation& sim, const TestSpec& spec,
                                         double cylinder_radius)
    : spec_(spec), radius_(cylinder_radius) {
  const Bounds bb = sphere_bounds(sim.el);
  double rmean = 0.0;
  for (double r : sim.el.radius) rmean += r;
  rmean /= static_cast<double>(sim.el.size());
  x_mid_ = 0.5 * (bb.lower.x() + bb.upper.x());
  const double half_middle = 0.5 * spec.middle_fraction * (bb.upper.x() - bb.lower.x());
  for (std::size_t i = 0; i < sim.el.size(); ++i) {
    const Vec3& p = sim.el.position[i];
    if (p.x() - bb.lower.x() <= spec.grip_thickness) {
      left_.push_back(static_cast<Index>(i));
    } else if (bb.upper.x() - p.x() <= spec.grip_thickness) {
      right_.push_back(static_cast<Index>(i));
    } else if (std::abs(p.x() - x_mid_) <= half_middle) {
      // Lateral surface: centre within 1.5 mean radii of the outer surface.
      const double rho = std::hypot(p.y(), p.z());
      if (rho + sim.el.radius[i] >= radius_ - 1.5 * rmean) {
        lateral_.push_back(static_cast<Index>(i));
        rho0_.push_back(rho);
      }
    }
  }
  if (left_.empty() || right_.empty())
    throw UserError("test.grip_thickness: a grip selects no element; make it thicker");
  // The grips are rigid: the test needs a gauge section of free elements between them (at
  // least two mean diameters long), or it measures the grips' interface.
  const double gauge = bb.upper.x() - bb.lower.x() - 2.0 * spec.grip_thickness;
  if (gauge < 4.0 * rmean) {
    std::ostringstream os;
    os << "test.grip_thickness: the grips (" << spec.grip_thickness << " m each, on a sample "
       << bb.upper.x() - bb.lower.x() << " m long) leave " << std::max(gauge, 0.0)
       << " m between them, expected at least two mean element diameters (" << 4.0 * rmean
       << " m); make the grips thinner";
    throw UserError(os.str());
  }
  if (spec.kind == TestKind::tensile && lateral_.empty())
    throw UserError("test.middle_fraction: no lateral-surface element in the middle part of the "
                    "sample between the grips (grips too thick for the sample, test.grip_thickness, "
                    "or a middle part too short)");
  cl0_ = centroid(sim.el, left_);
  cr0_ = centroid(sim.el, right_);
  sep0_ = cr0_.x() - cl0_.x();
  q0_ = sim.el.orientation;
  hold(sim);
  for (Index i : left_) grip_mass_[0] += sim.el.mass[static_cast<std::size_t>(i)];
  for (Index i : right_) grip_mass_[1] += sim.el.mass[static_cast<std::size_t>(i)];
  if (spec.method == LoadingMethod::relaxation) {
    increment_ = 1;
    set_strain(sim, capped(spec.increment), true);
  } else {
    start_loading(sim);
  }
}

// Grip degrees of freedom: tensile prescribes x only; bending and torsion clamp the grips.
void MechanicalTestStage::hold(Simulation& sim) const {
  const std::uint8_t mask = spec_.kind == TestKind::tensile ? 0x01 : Simulation::kFixAll;
  for (Index i : left_) sim.fixed[static_cast<std::size_t>(i)] |= mask;
  for (Index i : right_) sim.fixed[static_cast<std::size_t>(i)] |= mask;
}

// Tensile loading: the grips move apart at ±rate sep0 / 2 along x. Their x is held, and the
// integrator's kick zeroes held components, so this is set after the kick (constrain) and at
// the start, for velocity fields and the kinetic energy; the motion itself is set_strain's.
void MechanicalTestStage::set_tensile_grip_velocity(Simulation& sim) const {
  const double v = 0.5 * spec_.strain_rate * sep0_;
  for (Index i : left_) sim.el.velocity[static_cast<std::size_t>(i)].x() = -v;
  for (Index i : right_) sim.el.velocity[static_cast<std::size_t>(i)].x() = v;
}

void MechanicalTestStage::constrain(Simulation& sim) {
  if (!done_ && spec_.method == LoadingMethod::loading && spec_.kind == TestKind::tensile)
    set_tensile_grip_velocity(sim);
}

void MechanicalTestStage::start_loading(Simulation& sim) {
  // The time derivative of set_strain's affine field at λ̇ = strain_rate: the interior moves
  // with the grips from the first step instead of being hit by them.
  auto& el = sim.el;
  const double rate = spec_.strain_rate;
  if (spec_.kind == TestKind::tensile) {
    for (std::size_t i = 0; i < el.size(); ++i)
      if (!(sim.fixed[i] & 0x01)) el.velocity[i].x() = rate * (el.position[i].x() - x_mid_);
    set_tensile_grip_velocity(sim);
    return;
  }
  // Each cross-section turns about its centre at the rate interpolated between the grips;
  // in bending (curvature rate k' = 2 w / sep0) the axis also deflects at
  // v_y = k'/2 (ξ² − (sep0/2)²), ξ = x − x_mid, so that the sections stay normal to it
  // (Euler–Bernoulli, exact in pure bending) and no transverse vibration is started.
  const bool bending = spec_.kind == TestKind::bending;
  const Vec3 axis = bending ? Vec3::UnitZ() : Vec3::UnitX();
  const double w = grip_angle(rate);  // rad/s, right grip
  const double kappa_rate = 2.0 * w / sep0_;
  for (std::size_t i = 0; i < el.size(); ++i) {
    if (sim.fixed[i] == Simulation::kFixAll) continue;
    const double xi = el.position[i].x() - x_mid_;
    const Vec3 omega = xi / (0.5 * sep0_) * w * axis;
    el.velocity[i] = omega.cross(el.position[i] - Vec3(el.position[i].x(), 0.0, 0.0));
    if (bending) el.velocity[i].y() += 0.5 * kappa_rate * (xi * xi - 0.25 * sep0_ * sep0_);
    el.angular_velocity[i] = omega;
  }
  // The grips turn rigidly about their centroids (as set_strain keeps them doing).
  for (int g = 0; g < 2; ++g) {
    const Vec3 omega = (g == 0 ? -w : w) * axis;
    const Vec3& c = g == 0 ? cl0_ : cr0_;
    for (Index idx : g == 0 ? left_ : right_) {
      const auto i = static_cast<std::size_t>(idx);
      el.velocity[i] = omega.cross(el.position[i] - c);
      el.angular_velocity[i] = omega;
    }
  }
}

bool MechanicalTestStage::cracked(const Simulation& sim) {
  if (!cracked_)
    for (std::uint8_t intact : sim.beams.intact)
      if (!intact) {
        cracked_ = true;
        break;
      }
  return cracked_;
}

double MechanicalTestStage::grip_angle(double lambda) const {
  // Right grip rotation; the left one turns the opposite way, the relative rotation is 2×.
  if (spec_.kind == TestKind::bending) return 0.5 * lambda * sep0_ / radius_;  // κ = λ/R
  return 0.5 * lambda * sep0_ / radius_;  // torsion: φ = γ sep0 / R
}

void MechanicalTestStage::set_strain(Simulation& sim, double lambda, bool affine_guess) {
  const double dlambda = lambda - lambda_;
  lambda_ = lambda;
  auto& el = sim.el;
  if (spec_.kind == TestKind::tensile) {
    const double u = 0.5 * lambda * sep0_;
    for (Index i : left_) el.position[static_cast<std::size_t>(i)].x() = sim.position0[static_cast<std::size_t>(i)].x() - u;
    for (Index i : right_) el.position[static_cast<std::size_t>(i)].x() = sim.position0[static_cast<std::size_t>(i)].x() + u;
    if (affine_guess) {
      // Interior elements follow the affine axial field: relaxation starts close to the answer.
      for (std::size_t i = 0; i < el.size(); ++i) {
        if (sim.fixed[i] & 0x01) continue;
        el.position[i].x() += dlambda * (el.position[i].x() - x_mid_);
      }
    }
    return;
  }
  const Vec3 axis = spec_.kind == TestKind::bending ? Vec3::UnitZ() : Vec3::UnitX();
  const double a = grip_angle(lambda);
  // While loading the grips turn at ±grip_angle(rate) (rad/s); relaxation increments are
  // jumps, with the grips at rest between them. Velocities: the time derivative of the
  // rigid motion, ω × (x − c) plus the free axial velocity.
  const double turn = spec_.method == LoadingMethod::loading ? grip_angle(spec_.strain_rate) : 0.0;
  auto place = [&](const std::vector<Index>& grip, const Vec3& c, double sign, int g) {
    const Quat R(Eigen::AngleAxisd(sign * a, axis));
    const Vec3 centre = c + Vec3(offset_[g], 0.0, 0.0);
    const Vec3 w = sign * turn * axis;
    for (Index idx : grip) {
      const auto i = static_cast<std::size_t>(idx);
      el.position[i] = centre + R * (sim.position0[i] - c);
      el.orientation[i] = (R * q0_[i]).normalized();
      el.velocity[i] = Vec3(velocity_[g], 0.0, 0.0) + w.cross(el.position[i] - centre);
      el.angular_velocity[i] = w;
    }
  };
  place(left_, cl0_, -1.0, 0);
  place(right_, cr0_, 1.0, 1);
  if (affine_guess) {
    // Interior: each cross-section rotated by the interpolated grip angle.
    const double da = grip_angle(dlambda);
    for (std::size_t i = 0; i < el.size(); ++i) {
      if (sim.fixed[i] == Simulation::kFixAll) continue;
      const double s = (el.position[i].x() - x_mid_) / (0.5 * sep0_);
      const Quat R(Eigen::AngleAxisd(s * da, axis));
      const Vec3 c(el.position[i].x(), 0.0, 0.0);
      el.position[i] = c + R * (el.position[i] - c);
      el.orientation[i] = (R * el.orientation[i]).normalized();
    }
  }
}

void MechanicalTestStage::prescribe(Simulation& sim) {
  if (done_) return;
  const bool free_axial = spec_.kind != TestKind::tensile;
  if (free_axial)
    for (int g = 0; g < 2; ++g) offset_[g] += sim.dt * velocity_[g];
  if (pending_increment_) {
    // Applied before the force evaluation of this step, so the loop's forces stay consistent.
    pending_increment_ = false;
    ++increment_;
    increment_start_ = sim.step;
    set_strain(sim, capped(static_cast<double>(increment_) * spec_.increment), true);
    return;
  }
  if (spec_.method == LoadingMethod::loading) {
    // Grips move with the nominal strain rate (their velocities: set_strain, constrain), up
    // to test.max_strain, where after_forces stops the test at once.
    set_strain(sim, capped(spec_.strain_rate * sim.time), false);
  } else if (free_axial) {
    set_strain(sim, lambda_, false);  // the grips at their new axial positions
  }
}

double MechanicalTestStage::grip_load(const Simulation& sim, bool right_grip) const {
  const auto& grip = right_grip ? right_ : left_;
  const Vec3 c = centroid(sim.el, grip);
  const double sense = right_grip ? -1.0 : 1.0;  // the sample pulls the right grip back (−x)
  if (spec_.kind == TestKind::tensile) {
    double f = 0.0;
    for (Index i : grip) f += sim.el.force[static_cast<std::size_t>(i)].x();
    return sense * f;
  }
  const Vec3 axis = spec_.kind == TestKind::bending ? Vec3::UnitZ() : Vec3::UnitX();
  double m = 0.0;
  for (Index idx : grip) {
    const auto i = static_cast<std::size_t>(idx);
    m += ((sim.el.position[i] - c).cross(sim.el.force[i]) + sim.el.torque[i]).dot(axis);
  }
  return sense * m;
}

TestRecord MechanicalTestStage::measure(const Simulation& sim) const {
  TestRecord r;
  r.step = sim.step;
  r.time = sim.time;
  r.strain = lambda_;
  const double qr = grip_load(sim, true);
  const double ql = grip_load(sim, false);
  r.load = 0.5 * (qr + ql);
  r.imbalance = 0.5 * std::abs(qr - ql);
  const double R = radius_;
  const double pi = std::numbers::pi;
  switch (spec_.kind) {
    case TestKind::tensile: r.stress = r.load / (pi * R * R); break;
    case TestKind::bending: r.stress = r.load * R / (0.25 * pi * R * R * R * R); break;
    case TestKind::torsion: r.stress = 2.0 * r.load / (pi * R * R * R); break;
    case TestKind::none: break;
  }
  if (!lateral_.empty()) {
    double s = 0.0;
    for (std::size_t k = 0; k < lateral_.size(); ++k) {
      const Vec3& p = sim.el.position[static_cast<std::size_t>(lateral_[k])];
      s += (std::hypot(p.y(), p.z()) - rho0_[k]) / rho0_[k];
    }
    r.lateral_strain = s / static_cast<double>(lateral_.size());
  }
  return r;
}

void MechanicalTestStage::after_forces(Simulation& sim) {
  if (done_) return;
  if (spec_.kind != TestKind::tensile) {
    // Axial motion of the bending / torsion grips under the sample's net axial force on them
    // (symplectic Euler with prescribe's position update), damped like the elements when
    // the damping is local.
    const auto& in = sim.config.integrator;
    for (int g = 0; g < 2; ++g) {
      double f = 0.0;
      for (Index i : g ? right_ : left_) f += sim.el.force[static_cast<std::size_t>(i)].x();
      if (in.damping == DampingKind::local && velocity_[g] != 0.0)
        f -= in.alpha * std::abs(f) * (velocity_[g] > 0.0 ? 1.0 : -1.0);
      velocity_[g] += sim.dt * f / grip_mass_[g];
    }
  }
  auto finish_if_failed = [&](const TestRecord& r) {
    peak_ = std::max(peak_, r.stress);
    if (peak_ > 0.0 && r.stress < spec_.stop_drop * peak_ && cracked(sim)) {
      done_ = true;
      done_reason_ = "test_failure";
    } else if (at_max_strain()) {
      done_ = true;
      done_reason_ = "test_max_strain";
    }
  };
  if (spec_.method == LoadingMethod::loading) {
    // A record every check_interval steps, and one at max_strain, whatever the step.
    if (sim.step % spec_.check_interval != 0 && !at_max_strain()) return;
    const TestRecord r = measure(sim);
    records_.push_back(r);
    finish_if_failed(r);
    return;
  }
  // Relaxation: equilibrium when the load has settled and both grips carry the same load.
  if (sim.step == 0 || sim.step % spec_.check_interval != 0) return;
  TestRecord r = measure(sim);
  const double scale = std::max(std::abs(r.load), 1e-300);
  const bool settled = std::abs(r.load - last_load_) <= spec_.tolerance * scale &&
                       r.imbalance <= spec_.tolerance * scale;
  const bool budget = sim.step - increment_start_ >= spec_.max_relax_steps;
  last_load_ = r.load;
  if (!settled && !budget) return;
  r.converged = settled;
  if (!settled) ++unconverged_;
  records_.push_back(r);
  finish_if_failed(r);
  if (done_) return;
  if (increment_ >= spec_.increments) {
    done_ = true;
    done_reason_ = "test_increments";
    return;
  }
  pending_increment_ = true;
}

double MechanicalTestStage::progress(const Simulation&) const {
  double f = spec_.max_strain > 0.0 ? std::abs(lambda_) / spec_.max_strain : -1.0;
  if (spec_.method == LoadingMethod::relaxation && spec_.increments > 0)
    f = std::max(f, static_cast<double>(increment_ - 1) / static_cast<double>(spec_.increments));
  return std::min(f, 1.0);
}

bool MechanicalTestStage::wants_stop(const Simulation&, std::string& reason) {
  if (done_) reason = done_reason_;
  return done_;
}

TestResult MechanicalTestStage::result() const {
  TestResult res;
  res.kind = spec_.kind;
  res.unconverged = unconverged_;
  res.failed = done_reason_ == "test_failure";
  for (const auto& r : records_) {
    if (r.stress > res.peak_stress) {
      res.peak_stress = r.stress;
      res.peak_strain = r.strain;
    }
  }
  // Elastic slope: least squares through the origin over the linear part (records up to half
  // the peak stress when the sample failed, all records otherwise).
  double sxx = 0.0, sxy = 0.0, slat = 0.0;
  for (const auto& r : records_) {
    if (r.strain <= 0.0) continue;
    if (res.failed && r.stress > 0.5 * res.peak_stress) break;
    sxx += r.strain * r.strain;
    sxy += r.strain * r.stress;
    slat += r.strain * r.lateral_strain;
  }
  if (sxx > 0.0) {
    res.modulus = sxy / sxx;
    if (spec_.kind == TestKind::tensile) {
      res.young_modulus = res.modulus;
      res.poisson_ratio = -slat / sxx;
    }
  } else {
    // Nothing to fit (no record at a positive strain: the run stopped before its first one):
    // nan, not a modulus of 0.
    res.modulus = kNaN;
    if (spec_.kind == TestKind::tensile) res.young_modulus = res.poisson_ratio = kNaN;
  }
  if (records_.empty()) res.peak_stress = res.peak_strain = kNaN;
  return res;
}

TestResult run_mechanical_test(const Sample& sample, const RunConfig& config,
                               std::vector<TestRecord>* records) {
  if (config.test.kind == TestKind::none) throw UserError("test.type: no mechanical test set");
  State st = assemble(sample, config.material, config.beam);
  Simulation sim(std::move(st.elements), std::move(st.beams), config);
  setup_scene(sim, sample.shape);
  const RunResult run = sim.run();
  const auto* test = sim.find_stage<MechanicalTestStage>();
  GRANOSIM_CHECK(test != nullptr, "mechanical test stage missing");
  if (records) *records = test->records();
  TestResult res = test->result();
  res.stop_reason = run.stop_reason;
  res.records = static_cast<std::int64_t>(test->records().size());
  return res;
}

}  // namespace granosim

// Integrator tests (DESIGN.md 3.3): rotation update, order of accuracy, energy conservation,
// damping laws, stability guard, thread-count determinism.
#include <omp.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/measure/observers.hpp"
#include "core/model/failure.hpp"
#include "core/scene/boundary.hpp"
#include "core/state/error.hpp"
#include "support.hpp"

using namespace granosim;
using granosim::test::basic_config;
using granosim::test::make_sim;

namespace {

// Two elements joined by one beam along x; element 0 clamped (all DOFs fixed).
Simulation axial_oscillator(const RunConfig& c) {
  const double a = 2e-6;
  auto s = test::list_sample({Vec3::Zero(), Vec3(a, 0, 0)}, {0.5 * a, 0.5 * a}, {{0, 1}});
  Simulation sim = make_sim(s, c);
  sim.fixed[0] = Simulation::kFixAll;
  return sim;
}

double axial_omega(const Simulation& sim) {
  return std::sqrt(axial_stiffness(sim.beams.ref[0], sim.beam_material) / sim.el.mass[1]);
}

// Torsional angular frequency of element 1 of axial_oscillator, sqrt(GJ / (L0 · 0.4 m r²)),
// from the closed forms (not from the element's stored inertia).
double torsion_omega(const Simulation& sim) {
  const double rb = sim.beams.ref[0].radius;
  const double gj = sim.beam_material.shear_modulus * 0.5 * std::numbers::pi * std::pow(rb, 4);
  const double inertia = 0.4 * sim.el.mass[1] * sim.el.radius[1] * sim.el.radius[1];
  return std::sqrt(gj / (sim.beams.ref[0].length0 * inertia));
}

// Rotation angle of q about x (q a rotation about x).
double twist_about_x(const Quat& q) { return 2.0 * std::atan2(q.x(), q.w()); }

}  // namespace

TEST_CASE("integrator: free rotation keeps a unit quaternion and the exact angle", "[integrator]") {
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-3;
  auto s = test::list_sample({Vec3::Zero()}, {1e-6}, {});
  Simulation sim = make_sim(s, c);
  const Vec3 axis = Vec3(1, 2, -0.5).normalized();
  const double rate = 7.3;  // rad/s
  sim.el.angular_velocity[0] = rate * axis;
  const int n = 10000;
  for (int k = 0; k < n; ++k) sim.advance();
  const Quat q = sim.el.orientation[0];
  CHECK(q.norm() == Approx(1.0).epsilon(1e-14));
  const Quat expected(Eigen::AngleAxisd(rate * n * 1e-3, axis));
  CHECK(q.angularDistance(expected) < 1e-9);
}

TEST_CASE("integrator: rotations about two axes compose in the world frame", "[integrator]") {
  // ω is a world-frame vector (DESIGN.md 3.3): q ← exp(ω dt) ⊗ q. Turning about x, then
  // about y gives q_y q_x; the body-frame update q ⊗ exp(ω dt) would give q_x q_y, which
  // differs by 2 asin of |sin a sin b| ≈ 0.6 rad here. The single-axis case above cannot
  // tell the two apart.
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-3;
  Simulation sim = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
  const int n = 1000;
  sim.el.angular_velocity[0] = 0.9 * Vec3::UnitX();  // rad/s: 0.9 rad in n steps
  for (int k = 0; k < n; ++k) sim.advance();
  sim.el.angular_velocity[0] = 0.7 * Vec3::UnitY();
  for (int k = 0; k < n; ++k) sim.advance();
  const Quat qx(Eigen::AngleAxisd(0.9, Vec3::UnitX()));
  const Quat qy(Eigen::AngleAxisd(0.7, Vec3::UnitY()));
  CHECK(sim.el.orientation[0].angularDistance(qy * qx) < 1e-9);
  CHECK((qx * qy).angularDistance(qy * qx) > 0.1);  // the order matters at these angles
}

TEST_CASE("integrator: velocity Verlet is second-order on an oscillator", "[integrator]") {
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  std::vector<double> errors;
  double w = 0.0;
  for (double frac : {0.1, 0.05, 0.025}) {
    Simulation probe = axial_oscillator(c);
    w = axial_omega(probe);
    c.integrator.time_step = frac / w;
    Simulation sim = axial_oscillator(c);
    const double amp = 1e-4 * sim.beams.ref[0].length0;
    sim.el.position[1].x() += amp;
    sim.compute_forces();
    // End a quarter period after 3 cycles, where x(t) is most sensitive to the phase error.
    const double T = 3.25 * 2.0 * std::numbers::pi / w;
    const auto steps = static_cast<int>(std::round(T / c.integrator.time_step));
    for (int k = 0; k < steps; ++k) sim.advance();
    const double x = sim.el.position[1].x() - sim.position0[1].x();
    errors.push_back(std::abs(x - amp * std::cos(w * sim.time)) / amp);
  }
  INFO("errors " << errors[0] << " " << errors[1] << " " << errors[2]);
  CHECK(errors[0] / errors[1] == Approx(4.0).epsilon(0.1));
  CHECK(errors[1] / errors[2] == Approx(4.0).epsilon(0.1));
}

TEST_CASE("integrator: undamped bonded lattice conserves energy over 1e5 steps", "[integrator]") {
  RunConfig c = basic_config();
  auto s = test::cubic_sample(3, 2e-6);
  Simulation sim = make_sim(s, c);
  // Small random velocities (deterministic): a mix of all modes, translation and rotation.
  std::uint64_t st = 12345;
  auto rnd = [&st]() {
    st = st * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(st >> 11) / 9007199254740992.0 - 0.5;
  };
  for (std::size_t i = 0; i < sim.el.size(); ++i) {
    sim.el.velocity[i] = 1e-2 * Vec3(rnd(), rnd(), rnd());
    sim.el.angular_velocity[i] = 1e4 * Vec3(rnd(), rnd(), rnd());
  }
  sim.compute_forces();
  const double e0 = sim.kinetic_energy() + elastic_energy(sim);
  double emin = e0, emax = e0;
  std::vector<double> samples;
  for (int k = 1; k <= 100000; ++k) {
    sim.advance();
    if (k % 100 == 0) {
      const double e = sim.kinetic_energy() + elastic_energy(sim);
      emin = std::min(emin, e);
      emax = std::max(emax, e);
      samples.push_back(e);
    }
  }
  // Bounded: symplectic fluctuation at dt = 0.1 √(m/k) stays within 1 %.
  CHECK((emax - emin) / e0 < 1e-2);
  // No drift: mean over the last tenth equals the mean over the first tenth.
  const std::size_t tenth = samples.size() / 10;
  double first = 0, last = 0;
  for (std::size_t k = 0; k < tenth; ++k) {
    first += samples[k];
    last += samples[samples.size() - 1 - k];
  }
  CHECK(std::abs(last - first) / first < 1e-3);
}

TEST_CASE("integrator: local damping removes the designed share per half cycle",
          "[integrator][damping]") {
  // m x'' = F − α|F| sign(v), F = −kx: over a half cycle the amplitude shrinks by
  // √((1 − α)/(1 + α)) (energy ½kA²(1−α) gained towards 0, ½kA'²(1+α) lost after).
  RunConfig c = basic_config();
  c.integrator.damping = DampingKind::local;
  c.integrator.alpha = 0.1;
  c.integrator.safety = 0.01;
  Simulation sim = axial_oscillator(c);
  const double amp = 1e-4 * sim.beams.ref[0].length0;
  sim.el.position[1].x() += amp;
  sim.compute_forces();
  std::vector<double> peaks;
  double prev = amp, prev2 = amp;
  for (int k = 0; k < 200000 && peaks.size() < 4; ++k) {
    sim.advance();
    const double x = std::abs(sim.el.position[1].x() - sim.position0[1].x());
    if (prev > x && prev >= prev2 && k > 2) peaks.push_back(prev);
    prev2 = prev;
    prev = x;
  }
  REQUIRE(peaks.size() == 4);
  const double ratio = std::sqrt(0.9 / 1.1);
  CHECK(peaks[0] / amp == Approx(ratio).epsilon(0.01));
  CHECK(peaks[3] / peaks[2] == Approx(ratio).epsilon(0.01));
}

namespace {

// Element 1 of the axial oscillator twisted by psi0 about the beam axis (x): a torsional
// oscillator, torque −(GJ/L0) ψ on an inertia 0.4 m r² (both ends' beam radius).
// Returns the twist angle of element 1 after every step.
std::vector<double> twist_history(RunConfig c, double psi0, int steps, double* omega) {
  Simulation sim = axial_oscillator(c);
  sim.el.orientation[1] = Quat(Eigen::AngleAxisd(psi0, Vec3::UnitX()));
  *omega = torsion_omega(sim);
  sim.compute_forces();
  std::vector<double> psi;
  for (int k = 0; k < steps; ++k) {
    sim.advance();
    psi.push_back(twist_about_x(sim.el.orientation[1]));
  }
  return psi;
}

}  // namespace

TEST_CASE("integrator: a twisted beam oscillates at sqrt(GJ / (L0 * 0.4 m r^2))", "[integrator]") {
  // Pins the rotational side of the loop: the torsional stiffness GJ/L0, the sphere's
  // inertia 0.4 m r² and the angular kick. Period from the zero crossings (linear
  // interpolation), two full periods.
  RunConfig c = basic_config();
  c.integrator.safety = 0.01;
  double omega = 0.0;
  const std::vector<double> psi = twist_history(c, 1e-4, 40000, &omega);
  Simulation probe = axial_oscillator(c);
  std::vector<double> crossings;  // in steps
  for (std::size_t k = 1; k < psi.size(); ++k)
    if ((psi[k - 1] > 0.0) != (psi[k] > 0.0))
      crossings.push_back(static_cast<double>(k) - psi[k] / (psi[k] - psi[k - 1]));
  REQUIRE(crossings.size() >= 5);
  const double period = (crossings[4] - crossings[0]) / 2.0 * probe.dt;
  CHECK(period == Approx(2.0 * std::numbers::pi / omega).epsilon(1e-3));
  // The amplitude is kept (no damping): the largest twist after 2 periods is still ψ0.
  double late = 0.0;
  for (std::size_t k = static_cast<std::size_t>(crossings[3]); k < psi.size(); ++k)
    late = std::max(late, std::abs(psi[k]));
  CHECK(late == Approx(1e-4).epsilon(1e-3));
}

TEST_CASE("integrator: local damping acts on the torques too", "[integrator][damping]") {
  // The rotational copy of the case above: T − α|T| sign(ω) shrinks each half cycle's
  // twist peak by √((1 − α)/(1 + α)).
  RunConfig c = basic_config();
  c.integrator.damping = DampingKind::local;
  c.integrator.alpha = 0.1;
  c.integrator.safety = 0.01;
  double omega = 0.0;
  const std::vector<double> psi = twist_history(c, 1e-4, 60000, &omega);
  std::vector<double> peaks;
  for (std::size_t k = 2; k < psi.size() && peaks.size() < 4; ++k)
    if (std::abs(psi[k - 1]) > std::abs(psi[k]) && std::abs(psi[k - 1]) >= std::abs(psi[k - 2]))
      peaks.push_back(std::abs(psi[k - 1]));
  REQUIRE(peaks.size() == 4);
  const double ratio = std::sqrt(0.9 / 1.1);
  CHECK(peaks[0] / 1e-4 == Approx(ratio).epsilon(0.01));
  CHECK(peaks[3] / peaks[2] == Approx(ratio).epsilon(0.01));
}

TEST_CASE("integrator: the stability estimate takes each beam's lighter end", "[integrator]") {
  // Radii r and 2r (masses m and 8 m) on one beam of radius 0.5 × 1.5 r and length 3 r:
  // dt_stable = √(m / (E A / L0)) with the small mass; auto time step = safety × it.
  const double r = 1e-6;
  RunConfig c = basic_config();
  c.integrator.auto_time_step = true;
  c.integrator.safety = 0.1;
  Simulation sim =
      make_sim(test::list_sample({Vec3::Zero(), Vec3(3 * r, 0, 0)}, {r, 2 * r}, {{0, 1}}), c);
  const double m = c.material.density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double rb = 0.5 * 1.5 * r;
  const double k = c.beam.young_modulus * std::numbers::pi * rb * rb / (3 * r);
  CHECK(sim.el.mass[0] == Approx(m).epsilon(1e-12));
  CHECK(sim.dt_stable == Approx(std::sqrt(m / k)).epsilon(1e-12));
  CHECK(sim.dt == Approx(0.1 * std::sqrt(m / k)).epsilon(1e-12));
}

TEST_CASE("integrator: beta damping decays at the designed rate", "[integrator][damping]") {
  // Linear oscillator, h = ω dt: one step of x += h v + β h²/2 a has determinant
  // 1 + h²(1 − β)/2, so the amplitude decays as (1 + h²(1 − β)/2)^{n/2}.
  RunConfig c = basic_config();
  c.integrator.damping = DampingKind::beta;
  c.integrator.beta = 3.0;
  c.integrator.auto_time_step = false;
  Simulation probe = axial_oscillator(c);
  const double w = axial_omega(probe);
  const double h = 0.05;
  c.integrator.time_step = h / w;
  Simulation sim = axial_oscillator(c);
  const double amp = 1e-4 * sim.beams.ref[0].length0;
  sim.el.position[1].x() += amp;
  sim.compute_forces();
  const int steps = static_cast<int>(20 * 2 * std::numbers::pi / h);
  double envelope = 0.0;
  const int window = static_cast<int>(2 * std::numbers::pi / h) + 2;
  for (int k = 1; k <= steps + window; ++k) {
    sim.advance();
    if (k > steps) {
      const double x = sim.el.position[1].x() - sim.position0[1].x();
      const double v = sim.el.velocity[1].x();
      envelope = std::max(envelope, std::sqrt(x * x + v * v / (w * w)));
    }
  }
  const double expected =
      std::pow(1.0 + h * h * (1.0 - 3.0) / 2.0, 0.5 * steps);  // envelope peaks at the window start
  CHECK(envelope / amp == Approx(expected).epsilon(0.03));
  CHECK(envelope / amp < 0.2);  // it really damps
}

TEST_CASE("integrator: a time step above the stability limit is caught by the guard",
          "[integrator][guard]") {
  RunConfig c = basic_config();
  c.integrator.auto_time_step = true;
  c.integrator.safety = 3.0;  // 3 × √(m/k): far beyond 2/ω_max
  c.stop.max_steps = 100000;
  c.integrator.guard_interval = 10;
  Simulation sim = make_sim(test::cubic_sample(3, 2e-6), c);
  sim.el.velocity[0] = Vec3(1e-3, 0, 0);
  bool snapshot = false;
  sim.on_snapshot = [&snapshot](const Simulation& s) { snapshot = s.step > 0; };
  try {
    sim.run();
    FAIL("no NumericalError");
  } catch (const NumericalError& e) {
    const std::string msg = e.what();
    CHECK_THAT(msg, Catch::Contains("time step is the likely cause"));
    CHECK(snapshot);
  }
}

TEST_CASE("integrator: results are identical for 1 and 2 threads", "[integrator][determinism]") {
  RunConfig c = basic_config();
  GroupSpec pull;
  pull.name = "right";
  pull.region.kind = RegionKind::face;
  pull.region.face_axis = 0;
  pull.region.face_side = 1;
  pull.region.thickness = 1.5e-6;
  pull.has_velocity = true;
  pull.velocity = Vec3(0.5, 0.1, 0);
  GroupSpec hold = pull;
  hold.name = "left";
  hold.region.face_side = -1;
  hold.has_velocity = false;
  hold.fix_translation = {true, true, true};
  c.groups = {hold, pull};
  std::vector<std::vector<Vec3>> results;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    Simulation sim = make_sim(test::cubic_sample(8, 2e-6), c);
    sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
    sim.el.angular_velocity[5] = Vec3(1e5, -2e5, 3e5);
    for (int k = 0; k < 300; ++k) sim.advance();
    std::vector<Vec3> r = sim.el.position;
    r.insert(r.end(), sim.el.angular_velocity.begin(), sim.el.angular_velocity.end());
    results.push_back(r);
  }
  omp_set_num_threads(omp_get_num_procs());
  REQUIRE(results[0].size() == results[1].size());
  bool identical = true;
  for (std::size_t i = 0; i < results[0].size(); ++i)
    identical = identical && (results[0][i].array() == results[1][i].array()).all();
  CHECK(identical);
}

// The gather (Simulation::beam_forces) sums each element's beam records in incidence order,
// four elements interleaved: the result must be, bit for bit, the plain sum in that order.
// Threads take the chunks (4 here) as they become free, and an element whose chunks were
// evaluated by several threads waits for all of them: 3 threads on fewer cores exercise that.
TEST_CASE("integrator: element loads are the beam records summed in incidence order",
          "[integrator][determinism]") {
  RunConfig c = basic_config();
  for (const bool with_virial : {false, true}) {
    for (int threads : {1, 2, 3}) {
      omp_set_num_threads(threads);
      Simulation sim = make_sim(test::cubic_sample(9, 2e-6), c);
      sim.compute_virial = with_virial;
      // A deformed, rotated state with unequal loads everywhere.
      for (std::size_t i = 0; i < sim.el.size(); ++i) {
        const double u = static_cast<double>((i * 7919) % 101) / 101.0 - 0.5;
        sim.el.position[i] += 2e-8 * Vec3(u, -0.7 * u, 0.3 - u);
        sim.el.orientation[i] =
            (sim.el.orientation[i] * Quat(Eigen::AngleAxisd(1e-3 * u, Vec3(1, 2, -1).normalized())))
                .normalized();
      }
      sim.beams.intact[3] = 0;  // a broken beam: zero record, out of the virial
      sim.compute_forces();
      bool identical = true;
      for (std::size_t i = 0; i < sim.el.size(); ++i) {
        Vec3 f = Vec3::Zero(), t = Vec3::Zero();
        for (std::size_t k = sim.incidence.offset[i]; k < sim.incidence.offset[i + 1]; ++k) {
          const BeamEndLoads& ld = sim.beams.load[static_cast<std::size_t>(sim.incidence.beam[k])];
          const bool second = sim.incidence.side[k] != 0;
          f += second ? Vec3(-ld.force1) : ld.force1;
          t += second ? ld.torque2 : ld.torque1;
        }
        identical = identical && (f.array() == sim.el.force[i].array()).all() &&
                    (t.array() == sim.el.torque[i].array()).all();
        if (with_virial) identical = identical && sim.virial[i] == detail::virial_trace(sim, i);
      }
      CHECK(identical);
      CHECK(sim.el.force[0].norm() > 0.0);
    }
  }
  omp_set_num_threads(omp_get_num_procs());
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A stage that makes element 0's velocity NaN at the end of step `at` (a blow-up between
// two guard checks).
struct PoisonAt : Stage {
  std::int64_t at;
  explicit PoisonAt(std::int64_t s) : at(s) {}
  std::string name() const override { return "poison"; }
  void constrain(Simulation& sim) override {
    if (sim.step == at) sim.el.velocity[0].x() = kNaN;
  }
};

}  // namespace

TEST_CASE("integrator: a rotation above 0.02 rad per step takes the exact angle", "[integrator]") {
  // Guards against: large-angle branch of rotation_quaternion using the full angle as the half.
  // |w| dt = 0.1 rad per step (> 0.02: the library-function branch), 100 steps: 10 rad.
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-3;
  Simulation sim = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
  const Vec3 axis = Vec3(1, 2, -0.5).normalized();
  sim.el.angular_velocity[0] = 100.0 * axis;
  for (int k = 0; k < 100; ++k) sim.advance();
  const Quat expected(Eigen::AngleAxisd(10.0, axis));
  CHECK(sim.el.orientation[0].angularDistance(expected) < 1e-9);
}

TEST_CASE("integrator: the stability estimate skips broken beams", "[integrator]") {
  // Radii r, r, r/2 on a chain 0-1-2; beam 1 (to the light element 2, the smaller
  // estimate) is broken before the Simulation is built: dt_stable = sqrt(m / k0) of beam 0.
  const double r = 1e-6;
  RunConfig c = basic_config();
  auto s = test::list_sample({Vec3::Zero(), Vec3(2 * r, 0, 0), Vec3(3.5 * r, 0, 0)},
                             {r, r, 0.5 * r}, {{0, 1}, {1, 2}});
  State st = assemble(s, c.material, c.beam);
  st.beams.intact[1] = 0;
  Simulation sim(std::move(st.elements), std::move(st.beams), c);
  const double m = sim.el.mass[0];
  const double k0 = axial_stiffness(sim.beams.ref[0], sim.beam_material);
  CHECK(sim.dt_stable == Approx(std::sqrt(m / k0)).epsilon(1e-12));
}

TEST_CASE("integrator: beta damping acts on rotations with the same law", "[integrator][damping]") {
  // Guards against: the beta term dropped from the angular drift. From a twist psi0 at rest, one
  // step of x += dt w + beta dt^2/2 a turns the element back by beta (w_t dt)^2 / 2 of psi0
  // (linear torsion, small angle).
  for (const double beta : {1.0, 3.0}) {
    RunConfig c = basic_config();
    c.integrator.damping = DampingKind::beta;
    c.integrator.beta = beta;
    c.integrator.auto_time_step = false;
    c.integrator.time_step = 1.0;  // replaced below
    const double wt = torsion_omega(axial_oscillator(c));
    const double h = 0.05;
    c.integrator.time_step = h / wt;
    Simulation sim = axial_oscillator(c);
    const double psi0 = 1e-4;
    sim.el.orientation[1] = Quat(Eigen::AngleAxisd(psi0, Vec3::UnitX()));
    sim.compute_forces();
    sim.advance();
    const double psi1 = twist_about_x(sim.el.orientation[1]);
    CHECK((psi0 - psi1) / psi0 == Approx(0.5 * beta * h * h).epsilon(5e-3));
  }
}

TEST_CASE("integrator: fixed components stay fixed under beta damping", "[integrator][damping]") {
  // Guards against: drift does not mask fixed components: with beta != 1 the drift adds
  // (beta - 1) dt^2/2 F/m even though the kick zeroed the velocity.
  RunConfig c = basic_config();
  c.integrator.damping = DampingKind::beta;
  c.integrator.beta = 3.0;
  Simulation sim = axial_oscillator(c);
  sim.fixed[1] = 0x01 | 0x08;  // x translation and x rotation of the loaded element held
  sim.el.position[1].x() += 1e-4 * sim.beams.ref[0].length0;             // axial force along x
  sim.el.orientation[1] = Quat(Eigen::AngleAxisd(1e-4, Vec3::UnitX()));  // torque about x
  const double x0 = sim.el.position[1].x();
  sim.compute_forces();
  REQUIRE(std::abs(sim.el.force[1].x()) > 0.0);
  REQUIRE(std::abs(sim.el.torque[1].x()) > 0.0);
  for (int k = 0; k < 10; ++k) sim.advance();
  CHECK(sim.el.position[1].x() == x0);
  const double psi = twist_about_x(sim.el.orientation[1]);
  CHECK(std::abs(psi - 1e-4) < 1e-9 * 1e-4);
}

TEST_CASE("integrator: a fixed rotation component keeps a zero angular velocity", "[integrator]") {
  // Guards against: kick ignores the rotation bits of the mask; the drift still masks dw, so only
  // the angular velocity shows it. Twisted oscillator, rotation x of element 1 held.
  RunConfig c = basic_config();
  Simulation sim = axial_oscillator(c);
  sim.fixed[1] = 0x08;
  sim.el.orientation[1] = Quat(Eigen::AngleAxisd(1e-4, Vec3::UnitX()));
  sim.compute_forces();
  REQUIRE(std::abs(sim.el.torque[1].x()) > 0.0);
  for (int k = 0; k < 5; ++k) sim.advance();
  CHECK(sim.el.angular_velocity[1].x() == 0.0);
}

TEST_CASE("integrator: guard speed, spin and non-finite loads", "[integrator][guard]") {
  // Guards against: auto threshold 0.2 sqrt(E/rho), deck max_speed ignored,
  // a NaN velocity not caught, spin speed without the radius, spin ignored,
  // state_is_finite ignoring the loads.
  RunConfig c = basic_config();         // E 100 GPa, rho 2200 kg/m^3
  c.integrator.auto_time_step = false;  // one element, no beam
  c.integrator.time_step = 1e-12;
  {
    Simulation sim = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
    const double guard = 0.2 * std::sqrt(100e9 / 2200.0);  // 1348.4 m/s
    CHECK(sim.guard_speed() == Approx(guard).epsilon(1e-12));
    sim.el.velocity[0] = Vec3(0.9 * guard, 0, 0);
    CHECK_NOTHROW(sim.check_stability());
    sim.el.velocity[0] = Vec3(1.1 * guard, 0, 0);
    CHECK_THROWS_WITH(sim.check_stability(), Catch::Contains("runaway"));
    // Spin: omega r = 1 m/s is harmless (omega = 1e6 rad/s is not a speed)...
    sim.el.velocity[0].setZero();
    sim.el.angular_velocity[0] = Vec3(0, 0, 1e6);
    CHECK_NOTHROW(sim.check_stability());
    // ...omega r = 2 x guard is a runaway.
    sim.el.angular_velocity[0] = Vec3(0, 0, 2.0 * guard / 1e-6);
    CHECK_THROWS_WITH(sim.check_stability(), Catch::Contains("runaway"));
    sim.el.angular_velocity[0].setZero();
    sim.el.velocity[0] = Vec3(kNaN, 0, 0);
    CHECK_THROWS_WITH(sim.check_stability(), Catch::Contains("non-finite"));
    sim.el.velocity[0].setZero();
    CHECK(sim.state_is_finite());
    sim.el.force[0] = Vec3(0, kNaN, 0);
    CHECK_FALSE(sim.state_is_finite());
    sim.el.force[0].setZero();
    sim.el.torque[0] = Vec3(0, 0, std::numeric_limits<double>::infinity());
    CHECK_FALSE(sim.state_is_finite());
  }
  {
    c.integrator.max_speed = 5.0;  // m/s
    Simulation sim = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
    CHECK(sim.guard_speed() == 5.0);
    sim.el.velocity[0] = Vec3(0, 6.0, 0);
    CHECK_THROWS_WITH(sim.check_stability(), Catch::Contains("runaway"));
  }
}

TEST_CASE("integrator: the guard runs before every output and at the end of the run",
          "[integrator][guard]") {
  // Guards against: no guard before an output and no final guard check. Element 0 turns
  // NaN at the end of step 5; the regular guard interval (1000) is never reached in 20 steps.
  RunConfig c = basic_config();
  c.integrator.guard_interval = 1000;
  c.stop.max_steps = 20;
  for (const std::int64_t curve_every : {1, 1000}) {
    c.output.curve_every = curve_every;
    Simulation sim = make_sim(test::cubic_sample(2, 2e-6), c);
    sim.add_stage(std::make_unique<PoisonAt>(5));
    int rows = 0, bad_rows = 0;
    sim.on_output = [&](const Simulation& s) {
      ++rows;
      if (!s.state_is_finite()) ++bad_rows;
    };
    std::int64_t stopped_at = -1;
    try {
      sim.run();
    } catch (const NumericalError&) {
      stopped_at = sim.step;
    }
    INFO("curve_every " << curve_every << ", rows " << rows);
    CHECK(bad_rows == 0);
    // curve_every 1: the guard before step 5's row stops the run there; otherwise the final
    // check after step 20.
    CHECK(stopped_at == (curve_every == 1 ? 5 : 20));
  }
}

TEST_CASE("integrator: element density is the material density over the volume fraction",
          "[integrator][sample]") {
  // Volume fraction 0.5: mass = 2 rho 4/3 pi r^3, inertia 0.4 m r^2.
  RunConfig c = basic_config();
  Sample s = test::list_sample({Vec3::Zero()}, {1e-6}, {});
  s.report.volume_fraction = 0.5;
  State st = assemble(s, c.material, c.beam);
  const double m = 2.0 * 2200.0 * 4.0 / 3.0 * std::numbers::pi * 1e-18;
  CHECK(st.elements.mass[0] == Approx(m).epsilon(1e-12));
  CHECK(st.elements.inertia[0] == Approx(0.4 * m * 1e-12).epsilon(1e-12));
}

TEST_CASE("integrator: beam reference directions are in each end's own frame",
          "[integrator][beam]") {
  // Guards against: dir2 / perp2 from the first element's frame; equal when both ends have
  // the same orientation, as in every generated sample.
  Elements el;
  el.resize(2);
  el.position[1] = Vec3(2e-6, 0, 0);
  el.radius = {1e-6, 1e-6};
  el.orientation[1] = Quat(Eigen::AngleAxisd(0.7, Vec3(0, 1, 1).normalized()));
  const BeamRef r = make_beam_ref(el, 0, 1, 0.5);
  const Mat3 Rb = el.orientation[1].toRotationMatrix();
  CHECK((Rb * r.dir2 - Vec3::UnitX()).norm() < 1e-14);
  CHECK((r.dir1 - Vec3::UnitX()).norm() < 1e-14);
  CHECK((Rb * r.perp2 - r.perp1).norm() < 1e-14);
  CHECK(std::abs(r.perp1.dot(Vec3::UnitX())) < 1e-14);
}

TEST_CASE("integrator: assemble keeps a sample's saved orientations", "[integrator][sample]") {
  // Guards against: saved orientations dropped.
  RunConfig c = basic_config();
  Sample s = test::list_sample({Vec3::Zero(), Vec3(2e-6, 0, 0)}, {1e-6, 1e-6}, {{0, 1}});
  const Quat q(Eigen::AngleAxisd(0.4, Vec3(1, -1, 2).normalized()));
  s.orientation = {q, q};
  const State st = assemble(s, c.material, c.beam);
  CHECK(st.elements.orientation[1].angularDistance(q) < 1e-15);
}

TEST_CASE("integrator: the loads after a step are those of the prescribed positions",
          "[integrator]") {
  // Guards against: forces evaluated before the stages prescribe the kinematics. A face pulled
  // at 0.5 m/s: after each step the stored loads equal a fresh evaluation on the same state.
  RunConfig c = basic_config();
  GroupSpec pull = test::face_group("pull", 0, +1, 1.2e-6, {false, false, false});
  pull.has_velocity = true;
  pull.velocity = Vec3(0.5, 0, 0);
  c.groups = {pull};
  Simulation sim = make_sim(test::cubic_sample(3, 2e-6), c);
  sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
  sim.compute_forces();
  for (int k = 0; k < 5; ++k) sim.advance();
  const std::vector<Vec3> f = sim.el.force;
  sim.compute_forces();
  bool same = true;
  for (std::size_t i = 0; i < f.size(); ++i) same = same && f[i] == sim.el.force[i];
  CHECK(same);
}

TEST_CASE("integrator: run() starts from the loads of the initial state", "[integrator]") {
  // Guards against: no force evaluation before the first half kick. One step of run() equals
  // compute_forces() + advance() on a stretched oscillator.
  RunConfig c = basic_config();
  c.stop.max_steps = 1;
  Simulation a = axial_oscillator(c), b = axial_oscillator(c);
  a.el.position[1].x() += 1e-4 * a.beams.ref[0].length0;
  b.el.position[1].x() = a.el.position[1].x();
  a.compute_forces();
  a.advance();
  b.run();
  CHECK(b.step == 1);
  CHECK(b.el.position[1] == a.el.position[1]);
  CHECK(b.el.velocity[1] == a.el.velocity[1]);
}

// ---- mutation audit: run loop, guard, damping at rest, state and assemble ----

TEST_CASE("integrator: local damping leaves the load of an element at rest undamped",
          "[integrator][damping]") {
  // Guards against: sign(0) taken as +1 or -1 in F - alpha |F| sign(v). From rest the first
  // half kick is the undamped h F/m, so one step moves the stretched element by dt^2/2 F/m.
  RunConfig c = basic_config();
  c.integrator.damping = DampingKind::local;
  c.integrator.alpha = 0.5;
  Simulation sim = axial_oscillator(c);
  sim.el.position[1].x() += 1e-4 * sim.beams.ref[0].length0;
  sim.compute_forces();
  const double f0 = sim.el.force[1].x();
  REQUIRE(f0 < 0.0);
  const double x0 = sim.el.position[1].x();
  sim.advance();
  CHECK(sim.el.position[1].x() - x0 ==
        Approx(0.5 * sim.dt * sim.dt * f0 / sim.el.mass[1]).epsilon(1e-9));
}

TEST_CASE("integrator: the guard catches a non-finite spin or position", "[integrator][guard]") {
  // Guards against: the guard testing only the velocity, state_is_finite skipping the
  // orientation or the angular velocity.
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-12;
  Simulation sim = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
  CHECK_NOTHROW(sim.check_stability());
  sim.el.angular_velocity[0] = Vec3(0, kNaN, 0);
  CHECK_THROWS_WITH(sim.check_stability(), Catch::Contains("non-finite"));
  CHECK_FALSE(sim.state_is_finite());
  sim.el.angular_velocity[0].setZero();
  sim.el.position[0] = Vec3(0, 0, kNaN);
  CHECK_THROWS_WITH(sim.check_stability(), Catch::Contains("non-finite"));
  CHECK_FALSE(sim.state_is_finite());
  sim.el.position[0].setZero();
  sim.el.orientation[0].coeffs() = Eigen::Vector4d(kNaN, 0, 0, 1);
  CHECK_FALSE(sim.state_is_finite());
  sim.el.orientation[0] = Quat::Identity();
  CHECK(sim.state_is_finite());
}

TEST_CASE("integrator: the guard trips only above its speed", "[integrator][guard]") {
  // Guards against: a speed equal to the threshold reported as a runaway (the check is "a
  // speed above the guard threshold", simulation.hpp).
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-12;
  c.integrator.max_speed = 5.0;
  Simulation sim = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
  sim.el.velocity[0] = Vec3(0, 0, 5.0);
  CHECK_NOTHROW(sim.check_stability());
  sim.el.velocity[0] = Vec3(0, 0, 5.0000001);
  CHECK_THROWS_WITH(sim.check_stability(), Catch::Contains("runaway"));
}

TEST_CASE("integrator: the guard message blames the time step only above 0.3 x the estimate",
          "[integrator][guard]") {
  // Guards against: the cause chosen without the dt / dt_stable ratio.
  RunConfig c = basic_config();
  c.integrator.max_speed = 1.0;
  for (const double safety : {0.1, 0.5}) {
    c.integrator.safety = safety;
    Simulation sim = axial_oscillator(c);
    sim.el.velocity[1] = Vec3(2.0, 0, 0);
    try {
      sim.check_stability();
      FAIL("no NumericalError");
    } catch (const NumericalError& e) {
      const std::string msg = e.what();
      INFO(msg);
      CHECK_THAT(msg, Catch::Contains(safety < 0.3 ? "the time step looks safe"
                                                   : "the time step is the likely cause"));
    }
  }
}

TEST_CASE("integrator: the guard speed uses the element density", "[integrator][guard]") {
  // Guards against: the material density instead of the element density (material density /
  // volume fraction, DESIGN.md 3.1) in the bar wave speed sqrt(E / rho).
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-12;
  Sample s = test::list_sample({Vec3::Zero()}, {1e-6}, {});
  s.report.volume_fraction = 0.5;
  Simulation sim = make_sim(s, c);
  CHECK(sim.guard_speed() == Approx(0.2 * std::sqrt(100e9 / (2200.0 / 0.5))).epsilon(1e-12));
}

TEST_CASE("integrator: run stops at max_time and reports steps and time", "[integrator]") {
  // Guards against: a strict time > max_time test (one step too many) and max_time ignored.
  // dt = 0.25 s is exact in binary: the time reaches 1.0 exactly after 4 steps.
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 0.25;
  c.stop.max_steps = 100;
  c.stop.max_time = 1.0;
  Simulation sim = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
  const RunResult r = sim.run();
  CHECK(r.stop_reason == "max_time");
  CHECK(r.steps == 4);
  CHECK(r.time == 1.0);
  // max_steps first when both are reached on the same step
  c.stop.max_steps = 3;
  Simulation sim2 = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
  const RunResult r2 = sim2.run();
  CHECK(r2.stop_reason == "max_steps");
  CHECK(r2.steps == 3);
  CHECK(r2.time == 0.75);
}

TEST_CASE("integrator: an interrupt flag stops the run before the next step", "[integrator]") {
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-12;
  Simulation sim = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
  std::atomic<bool> flag{true};
  sim.interrupt = &flag;
  const RunResult r = sim.run();
  CHECK(r.stop_reason == "interrupted");
  CHECK(r.steps == 0);
}

TEST_CASE("integrator: curve rows and snapshots at their intervals and once at the end",
          "[integrator]") {
  // Guards against: the last row or snapshot written twice when the last step is an output
  // step, snapshots off by a step. Rows at step 0, every curve_every and the last step;
  // snapshots at step 0, every field_every and the last step.
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-12;
  c.output.curve_every = 2;
  c.output.field_every = 3;
  for (const std::int64_t last : {6, 7}) {
    c.stop.max_steps = last;
    Simulation sim = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
    std::vector<std::int64_t> rows, snaps;
    sim.on_output = [&](const Simulation& s) { rows.push_back(s.step); };
    sim.on_snapshot = [&](const Simulation& s) { snaps.push_back(s.step); };
    sim.run();
    INFO("max_steps " << last);
    if (last == 6) {
      CHECK(rows == std::vector<std::int64_t>{0, 2, 4, 6});
      CHECK(snaps == std::vector<std::int64_t>{0, 3, 6});
    } else {
      CHECK(rows == std::vector<std::int64_t>{0, 2, 4, 6, 7});
      CHECK(snaps == std::vector<std::int64_t>{0, 3, 6, 7});
    }
  }
}

TEST_CASE("integrator: no snapshot is written from a state that blew up", "[integrator][guard]") {
  // Guards against: no guard before a snapshot, and the blow-up snapshot taken of a
  // non-finite state. Element 0 turns NaN at the end of step 5, the guard interval is never
  // reached: with a snapshot every step the guard stops the run at step 5; with snapshots at
  // the ends only the final check stops it, and the last snapshot is the initial one.
  RunConfig c = basic_config();
  c.integrator.guard_interval = 1000;
  c.output.curve_every = 1000;
  c.stop.max_steps = 20;
  for (const std::int64_t field_every : {1, 0}) {
    c.output.field_every = field_every;
    Simulation sim = make_sim(test::cubic_sample(2, 2e-6), c);
    sim.add_stage(std::make_unique<PoisonAt>(5));
    int snaps = 0, bad = 0;
    sim.on_snapshot = [&](const Simulation& s) {
      ++snaps;
      if (!s.state_is_finite()) ++bad;
    };
    std::int64_t stopped_at = -1;
    try {
      sim.run();
    } catch (const NumericalError&) {
      stopped_at = sim.step;
    }
    INFO("field_every " << field_every << ", snapshots " << snaps);
    CHECK(bad == 0);
    CHECK(stopped_at == (field_every == 1 ? 5 : 20));
    CHECK(snaps == (field_every == 1 ? 5 : 1));  // steps 0-4, or step 0
  }
}

TEST_CASE("integrator: auto time step errors name the cause", "[integrator]") {
  // Guards against: the two messages swapped (no beam at all / no usable beam).
  RunConfig c = basic_config();
  c.integrator.auto_time_step = true;
  CHECK_THROWS_WITH(make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c),
                    Catch::Contains("needs at least one beam"));
  auto s = test::list_sample({Vec3::Zero(), Vec3(2e-6, 0, 0)}, {1e-6, 1e-6}, {{0, 1}});
  State st = assemble(s, c.material, c.beam);
  st.beams.intact[0] = 0;  // the only beam broken: no estimate
  CHECK_THROWS_WITH(Simulation(std::move(st.elements), std::move(st.beams), c),
                    Catch::Contains("no usable beam stiffness"));
}

TEST_CASE("integrator: intact_count counts the unbroken beams", "[integrator][state]") {
  RunConfig c = basic_config();
  State st = assemble(test::cubic_sample(2, 2e-6), c.material, c.beam);
  REQUIRE(st.beams.size() == 12);
  CHECK(st.beams.intact_count() == 12);
  st.beams.intact[3] = 0;
  st.beams.intact[7] = 0;
  CHECK(st.beams.intact_count() == 10);
}

TEST_CASE("integrator: assemble checks the volume fraction and saved beam refs",
          "[integrator][sample]") {
  // Guards against: a zero volume fraction accepted (infinite density), saved beam refs of
  // another count accepted, and a saved ref keeping its stored radius instead of the deck's
  // radius_ratio x mean radius.
  RunConfig c = basic_config();
  Sample s = test::list_sample({Vec3::Zero(), Vec3(3e-6, 0, 0)}, {1e-6, 2e-6}, {{0, 1}});
  s.report.volume_fraction = 0.0;
  CHECK_THROWS_AS(assemble(s, c.material, c.beam), UserError);
  s.report.volume_fraction = 1.0;
  BeamRef saved = make_beam_ref(assemble(s, c.material, c.beam).elements, 0, 1, 0.9);
  s.beam_refs = {saved, saved};
  CHECK_THROWS(assemble(s, c.material, c.beam));
  s.beam_refs = {saved};
  const State st = assemble(s, c.material, c.beam);
  CHECK(st.beams.ref[0].radius == Approx(0.5 * 0.5 * (1e-6 + 2e-6)).epsilon(1e-14));
  CHECK(st.beams.ref[0].length0 == saved.length0);
}

TEST_CASE("integrator: a rotation just under 0.02 rad per step keeps the exact angle",
          "[integrator]") {
  // Guards against: a wrong coefficient in the Taylor series of sin(h)/|w| (largest at the
  // top of the series' range). |w| dt = 0.0199 rad per step, 5 000 steps about one axis:
  // the exponential map composes exactly, q = exp(w t / 2). With 1/60 for 1/120 in the
  // sin(h) series the angle is 8e-9 rad off after these steps.
  RunConfig c = basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-3;
  Simulation sim = make_sim(test::list_sample({Vec3::Zero()}, {1e-6}, {}), c);
  const Vec3 axis = Vec3(1, 2, -0.5).normalized();
  sim.el.angular_velocity[0] = 19.9 * axis;
  const int n = 5000;
  for (int k = 0; k < n; ++k) sim.advance();
  const Quat expected(Eigen::AngleAxisd(19.9 * n * 1e-3, axis));
  CHECK(sim.el.orientation[0].angularDistance(expected) < 1e-10);
}

// Boundary groups (core/scene/boundary): region selection, prescribed rigid motion, release,
// applied forces.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/scene/boundary.hpp"
#include "core/state/error.hpp"
#include "support.hpp"

using namespace granosim;

namespace {

constexpr double kA = 2e-6;  // lattice spacing, m

RegionSpec face(int axis, int side, double thickness) {
  RegionSpec r;
  r.kind = RegionKind::face;
  r.face_axis = axis;
  r.face_side = side;
  r.thickness = thickness;
  return r;
}

}  // namespace

TEST_CASE("boundary: regions select the expected elements", "[boundary]") {
  const Sample s = test::cubic_sample(5, kA);  // centres at 0, a, ..., 4a
  Simulation sim = test::make_sim(s, test::basic_config());
  // Face slab: centres within the thickness of the sphere bounding box face (at −a/2).
  CHECK(select_region(sim.el, face(0, -1, 0.6 * kA)).size() == 25);
  CHECK(select_region(sim.el, face(1, +1, 1.6 * kA)).size() == 50);
  RegionSpec box;
  box.kind = RegionKind::box;
  box.min = Vec3(-0.1, -0.1, -0.1) * kA;
  box.max = Vec3(1.1, 1.1, 4.1) * kA;
  CHECK(select_region(sim.el, box).size() == 2 * 2 * 5);
  RegionSpec cyl;
  cyl.kind = RegionKind::cylinder;
  cyl.axis_point = Vec3(2, 2, 0) * kA;
  cyl.axis = Vec3::UnitZ();
  cyl.radius = 1.05 * kA;  // the axis column and its 4 neighbours
  CHECK(select_region(sim.el, cyl).size() == 5 * 5);
  RegionSpec all;
  CHECK(select_region(sim.el, all).size() == 125);
}

TEST_CASE("boundary: a prescribed rigid rotation of the whole sample loads no beam",
          "[boundary]") {
  RunConfig c = test::basic_config();
  GroupSpec g;
  g.name = "all";
  g.has_rotation = true;
  g.rotation_axis = Vec3(1, 1, 0).normalized();
  g.angular_rate = 2e6;  // rad/s
  g.has_velocity = true;
  g.velocity = Vec3(0.3, 0, -0.2);
  c.groups = {g};
  Simulation sim = test::make_sim(test::cubic_sample(4, kA), c);
  sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
  sim.compute_forces();
  double fmax = 0.0;
  for (int k = 0; k < 2000; ++k) {
    sim.advance();
    for (const auto& f : sim.el.force) fmax = std::max(fmax, f.norm());
  }
  // Reference force scale: a strain of 1e-9 of one beam.
  const double scale = 1e-9 * axial_stiffness(sim.beams.ref[0], sim.beam_material) * kA;
  CHECK(fmax < scale);
  // The rotation angle reached is the prescribed one.
  const double angle = g.angular_rate * sim.time;
  const Quat expected(Eigen::AngleAxisd(angle, g.rotation_axis));
  CHECK(sim.el.orientation[0].angularDistance(expected) < 1e-9);
  // Velocities of the rigid motion: v + ω × (x − c(t)), c(t) the moving centroid; the kinetic
  // energy and the velocity fields are written from them.
  Vec3 c0 = Vec3::Zero();
  for (const Vec3& x : sim.position0) c0 += x;
  c0 /= static_cast<double>(sim.el.size());
  const Vec3 w = g.angular_rate * g.rotation_axis;
  const Vec3 centre = c0 + g.velocity * sim.time;
  double vmax = 0.0;
  for (std::size_t i = 0; i < sim.el.size(); ++i) {
    const Vec3 expected_v = g.velocity + w.cross(sim.el.position[i] - centre);
    CHECK((sim.el.velocity[i] - expected_v).norm() < 1e-9 * expected_v.norm() + 1e-15);
    CHECK((sim.el.angular_velocity[i] - w).norm() < 1e-12 * w.norm());
    vmax = std::max(vmax, (expected_v - g.velocity).norm());
  }
  CHECK(vmax > 1.0);  // m/s: the spin part is not negligible (ω |x − c| ≈ 2e6 × 3e-6)
}

TEST_CASE("boundary: fixed components, release and applied force", "[boundary]") {
  RunConfig c = test::basic_config();
  GroupSpec hold;
  hold.name = "hold";
  hold.region = face(0, -1, 0.6 * kA);
  hold.fix_translation = {true, true, true};
  hold.fix_rotation = {true, true, true};
  GroupSpec push;
  push.name = "push";
  push.region = face(0, +1, 0.6 * kA);
  push.force = Vec3(1e-3, 0, 0);  // N, spread over the face
  push.release_time = 50 * 1e-12;
  c.groups = {hold, push};
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-12;
  Simulation sim = test::make_sim(test::cubic_sample(3, kA), c);
  auto* bc = static_cast<BoundaryStage*>(
      sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups)));
  REQUIRE(bc->find("push") != nullptr);
  sim.compute_forces();
  for (int k = 0; k < 40; ++k) sim.advance();
  const auto& held = bc->find("hold")->members;
  const auto& pushed = bc->find("push")->members;
  for (Index i : held) CHECK(sim.el.position[i] == sim.position0[i]);
  // Before release the pushed face has moved along +x; its total applied force is F.
  auto face_force = [&] {
    Vec3 f = Vec3::Zero();
    for (Index i : pushed) f += sim.el.force[i];
    return f;
  };
  CHECK(sim.el.position[pushed[0]].x() > sim.position0[pushed[0]].x());
  // The applied force on the same state, with and without the push: exactly F, shared
  // equally over the face (the beam forces cancel in the difference).
  const Vec3 with_push = face_force();
  const Vec3 first_before = sim.el.force[pushed[0]];
  const double release = push.release_time;
  const double now = sim.time;
  sim.time = release;  // release the push, same positions
  bc->prescribe(sim);
  sim.compute_forces();
  const Vec3 applied = with_push - face_force();
  CHECK(applied.x() == Approx(1e-3).epsilon(1e-9));
  CHECK(std::abs(applied.y()) < 1e-12);
  CHECK(std::abs(applied.z()) < 1e-12);
  CHECK((first_before - sim.el.force[pushed[0]]).x() ==
        Approx(1e-3 / static_cast<double>(pushed.size())).epsilon(1e-9));
  sim.time = now;
  for (int k = 0; k < 20; ++k) sim.advance();  // after release_time: only the beams act
  for (Index i : held) CHECK(sim.el.position[i] == sim.position0[i]);
  // A region selecting nothing is a user error naming the group.
  GroupSpec none;
  none.name = "nothing";
  none.region = face(0, -1, 0.0);
  none.region.kind = RegionKind::box;
  none.region.min = Vec3::Constant(1.0);
  none.region.max = Vec3::Constant(2.0);
  CHECK_THROWS_WITH(BoundaryStage(sim, {none}), Catch::Contains("nothing"));
}

// Boundary groups (core/scene/boundary): region selection, prescribed rigid motion, release,
// applied forces.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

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

// A group of every element turning about (1, 1, 0)/sqrt 2 at `rate` rad/s.
GroupSpec whole_sample_turning(double rate) {
  GroupSpec g;
  g.name = "all";
  g.has_rotation = true;
  g.rotation_axis = Vec3(1, 1, 0).normalized();
  g.angular_rate = rate;
  return g;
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
  GroupSpec g = whole_sample_turning(2e6);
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

TEST_CASE("boundary: a prescribed group keeps the imposed angular velocity under torques",
          "[boundary]") {
  // Guards against: a prescribed group's rotation DOFs left free: the second half kick adds
  // h T / I to the imposed omega. A translating face group whose neighbours are turned so
  // that their beams put torques on it; its angular velocity must stay exactly 0.
  RunConfig c = test::basic_config();
  GroupSpec g = test::face_group("slide", 0, -1, 1.2e-6, {false, false, false});
  g.has_velocity = true;
  g.velocity = Vec3(0.01, 0, 0);
  c.groups = {g};
  Simulation sim = test::make_sim(test::cubic_sample(3, 2e-6), c);
  auto* bc =
      static_cast<BoundaryStage*>(sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups)));
  for (std::size_t i = 0; i < sim.el.size(); ++i)
    sim.el.orientation[i] = Quat(Eigen::AngleAxisd(1e-3, Vec3(0.3, 1, 0.2).normalized()));
  sim.compute_forces();
  for (int k = 0; k < 3; ++k) sim.advance();
  double tmax = 0.0;
  for (Index i : bc->find("slide")->members) {
    tmax = std::max(tmax, sim.el.torque[static_cast<std::size_t>(i)].norm());
    CHECK(sim.el.angular_velocity[static_cast<std::size_t>(i)] == Vec3::Zero());
  }
  CHECK(tmax > 0.0);
}

TEST_CASE("boundary: fix_rotation alone holds the rotation of a group", "[boundary]") {
  // Guards against: fix_rotation ignored. A face group holding rotations only, on a lattice whose
  // other elements are turned (torques on the group): its orientations do not change.
  RunConfig c = test::basic_config();
  GroupSpec g = test::face_group("norot", 0, -1, 1.2e-6, {false, false, false});
  g.fix_rotation = {true, true, true};
  c.groups = {g};
  Simulation sim = test::make_sim(test::cubic_sample(3, 2e-6), c);
  auto* bc =
      static_cast<BoundaryStage*>(sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups)));
  const auto& members = bc->find("norot")->members;
  for (std::size_t i = 0; i < sim.el.size(); ++i)
    if (std::find(members.begin(), members.end(), static_cast<Index>(i)) == members.end())
      sim.el.orientation[i] = Quat(Eigen::AngleAxisd(1e-3, Vec3(0.3, 1, 0.2).normalized()));
  sim.compute_forces();
  for (int k = 0; k < 10; ++k) sim.advance();
  for (Index i : members) {
    CHECK(sim.el.orientation[static_cast<std::size_t>(i)].angularDistance(Quat::Identity()) == 0.0);
    CHECK(sim.el.angular_velocity[static_cast<std::size_t>(i)] == Vec3::Zero());
  }
}

TEST_CASE("boundary: a held group starts at rest", "[boundary]") {
  // Guards against: BoundaryStage::hold leaves the velocity of held components: a kFixAll element
  // is skipped by the kick, so it keeps a velocity that is reported but never integrated.
  RunConfig c = test::basic_config();
  c.groups = {test::face_group("hold", 0, -1, 1.2e-6, {true, true, true})};
  c.groups[0].fix_rotation = {true, true, true};
  Simulation sim = test::make_sim(test::cubic_sample(3, 2e-6), c);
  for (auto& v : sim.el.velocity) v = Vec3(0.2, -0.1, 0.05);
  auto* bc =
      static_cast<BoundaryStage*>(sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups)));
  sim.compute_forces();
  sim.advance();
  for (Index i : bc->find("hold")->members)
    CHECK(sim.el.velocity[static_cast<std::size_t>(i)] == Vec3::Zero());
}

TEST_CASE("boundary: a released fixed group is free to move", "[boundary]") {
  // Guards against: release does not rebuild the masks. Two elements on a stretched beam,
  // element 0 held by a face group released at step 10: it moves towards element 1 after.
  const double a = 2e-6;
  RunConfig c = test::basic_config();
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-11;
  c.groups = {test::face_group("hold", 0, -1, 0.6 * a, {true, true, true})};
  c.groups[0].release_time = 10 * 1e-11 - 1e-13;
  Simulation sim = test::make_sim(
      test::list_sample({Vec3::Zero(), Vec3(a, 0, 0)}, {0.5 * a, 0.5 * a}, {{0, 1}}), c);
  sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
  sim.el.position[1].x() += 1e-3 * a;
  sim.compute_forces();
  for (int k = 0; k < 9; ++k) sim.advance();
  CHECK(sim.el.position[0] == sim.position0[0]);
  for (int k = 0; k < 20; ++k) sim.advance();
  CHECK(sim.el.position[0].x() > sim.position0[0].x());
}

TEST_CASE("boundary: a prescribed rotation turns rotated elements in the world frame",
          "[boundary]") {
  // The turn is applied in the world frame, q <- R q0 (q0 R differs unless q0 = identity). All
  // elements start turned by q0 (0.5 rad about z, saved with the sample so the beams are
  // stress-free); the whole sample turns about (1, 1, 0)/sqrt 2.
  RunConfig c = test::basic_config();
  const GroupSpec g = whole_sample_turning(2e7);
  c.groups = {g};
  Sample s = test::cubic_sample(2, 2e-6);
  const Quat q0(Eigen::AngleAxisd(0.5, Vec3::UnitZ()));
  s.orientation.assign(s.size(), q0);
  Simulation sim = test::make_sim(s, c);
  sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
  for (int k = 0; k < 200; ++k) sim.advance();
  const Quat R(Eigen::AngleAxisd(g.angular_rate * sim.time, g.rotation_axis));
  REQUIRE(g.angular_rate * sim.time > 0.1);
  CHECK(sim.el.orientation[0].angularDistance(R * q0) < 1e-9);
}

TEST_CASE("boundary: an element on two held faces has one support record", "[boundary]") {
  // Guards against: an element in two face groups recorded twice: its reaction counted twice in the
  // element stress. Faces x- and y- held; a deformed lattice loads the held elements.
  RunConfig c = test::basic_config();
  c.groups = {test::face_group("x0", 0, -1, 1.2e-6, {true, true, true}),
              test::face_group("y0", 1, -1, 1.2e-6, {true, true, true})};
  Simulation sim = test::make_sim(test::cubic_sample(3, 2e-6), c);
  sim.record_contact_loads = true;
  sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
  for (std::size_t i = 0; i < sim.el.size(); ++i)
    sim.el.position[i] += 1e-8 * Vec3(0.3 + 0.1 * static_cast<double>(i % 5), 0.2, -0.1);
  sim.compute_forces();
  std::vector<int> count(sim.el.size(), 0);
  for (const auto& cl : sim.contact_loads) ++count[static_cast<std::size_t>(cl.element)];
  // Element 0 (x = y = 0) lies on both faces.
  CHECK(count[0] == 1);
  for (int n : count) CHECK(n <= 1);
}

TEST_CASE("boundary: sphere bounds and face slabs are measured from the sphere surfaces",
          "[boundary]") {
  // Guards against: lower bound from the centres and face sides swapped: a cube's two faces
  // select the same number, so only which elements tells them apart.
  const double a = 2e-6;
  Simulation sim = test::make_sim(test::cubic_sample(5, a), test::basic_config());
  const Bounds bb = sphere_bounds(sim.el);
  CHECK((bb.lower - Vec3::Constant(-0.5 * a)).norm() < 1e-20);
  CHECK((bb.upper - Vec3::Constant(4.5 * a)).norm() < 1e-20);
  RegionSpec r;
  r.kind = RegionKind::face;
  r.face_axis = 0;
  r.face_side = -1;
  r.thickness = 1.2 * a;  // the first layer only (centres 0.5 a inside the face)
  const auto lower = select_region(sim.el, r);
  CHECK(lower.size() == 25);
  for (Index i : lower) CHECK(sim.el.position[static_cast<std::size_t>(i)].x() == 0.0);
  r.face_side = +1;
  for (Index i : select_region(sim.el, r))
    CHECK(sim.el.position[static_cast<std::size_t>(i)].x() == Approx(4 * a));
}

// ---- mutation audit: support reactions, warnings, masks, flags ----

TEST_CASE("boundary: support reactions are -F on the held components at r n of the face",
          "[boundary]") {
  // Guards against: the reaction's sign, reactions on free components, no record unless x is
  // held, the arm without the radius or pointing inwards, reactions recorded when nobody
  // asks for them. Face x- holds x and z, face x+ holds y only (outward normals -x, +x).
  RunConfig c = test::basic_config();
  c.groups = {test::face_group("xz", 0, -1, 1.2e-6, {true, false, true}),
              test::face_group("y", 0, +1, 1.2e-6, {false, true, false})};
  for (const bool asked : {true, false}) {
    Simulation sim = test::make_sim(test::cubic_sample(3, 2e-6), c);
    sim.record_contact_loads = asked;
    auto* bc =
        static_cast<BoundaryStage*>(sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups)));
    // An irregular deformation: every held element carries a load in every direction.
    auto u = [](std::size_t i, std::size_t p) {
      return static_cast<double>((i * p) % 101) / 101.0 - 0.5;
    };
    for (std::size_t i = 0; i < sim.el.size(); ++i)
      sim.el.position[i] += 2e-8 * Vec3(u(i, 7919), u(i, 104729), u(i, 1299709));
    sim.compute_forces();
    if (!asked) {
      CHECK(sim.contact_loads.empty());
      continue;
    }
    const auto& lower = bc->find("xz")->members;
    const auto& upper = bc->find("y")->members;
    CHECK(sim.contact_loads.size() == lower.size() + upper.size());
    for (const auto& cl : sim.contact_loads) {
      const auto i = static_cast<std::size_t>(cl.element);
      const Vec3& f = sim.el.force[i];
      const double r = sim.el.radius[i];
      const bool on_lower = std::find(lower.begin(), lower.end(), cl.element) != lower.end();
      INFO("element " << i);
      if (on_lower) {
        CHECK(cl.force == Vec3(-f.x(), 0.0, -f.z()));
        CHECK(cl.arm == Vec3(-r, 0.0, 0.0));
      } else {
        CHECK(cl.force == Vec3(0.0, -f.y(), 0.0));
        CHECK(cl.arm == Vec3(r, 0.0, 0.0));
      }
      CHECK(f.norm() > 0.0);
    }
  }
}

TEST_CASE("boundary: only active face groups are supports", "[boundary]") {
  // Guards against: a held box group given a support record (no support plane) and a released
  // face group still used as a support. Every element of a 3 x 3 x 3 lattice is held by a box
  // group; the x- face group is released at t = 0.
  RunConfig c = test::basic_config();
  GroupSpec box;
  box.name = "box";
  box.region.kind = RegionKind::box;
  box.region.min = Vec3::Constant(-1.0);
  box.region.max = Vec3::Constant(1.0);
  box.fix_translation = {true, true, true};
  GroupSpec face = test::face_group("face", 0, -1, 1.2e-6, {true, true, true});
  face.release_time = 0.0;
  c.groups = {face, box};
  Simulation sim = test::make_sim(test::cubic_sample(3, 2e-6), c);
  sim.record_contact_loads = true;
  auto* bc =
      static_cast<BoundaryStage*>(sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups)));
  for (std::size_t i = 0; i < sim.el.size(); ++i)
    sim.el.position[i] += 1e-8 * Vec3(0.3 + 0.1 * static_cast<double>(i % 5), 0.2, -0.1);
  sim.compute_forces();
  CHECK(sim.contact_loads.size() == 9);  // the face group, not yet released
  bc->prescribe(sim);                    // t = 0 = release_time
  sim.compute_forces();
  CHECK(sim.contact_loads.empty());
  for (std::uint8_t m : sim.fixed) CHECK(m == 0x07);
}

TEST_CASE("boundary: a held component's velocity is zeroed when the group is set up",
          "[boundary]") {
  // Guards against: only x tested in the setup's velocity reset. A face group holding y only.
  RunConfig c = test::basic_config();
  c.groups = {test::face_group("y", 0, -1, 1.2e-6, {false, true, false})};
  Simulation sim = test::make_sim(test::cubic_sample(3, 2e-6), c);
  for (auto& v : sim.el.velocity) v = Vec3(0.2, -0.1, 0.05);
  auto* bc =
      static_cast<BoundaryStage*>(sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups)));
  const auto& m = bc->find("y")->members;
  for (std::size_t i = 0; i < sim.el.size(); ++i) {
    const bool held = std::find(m.begin(), m.end(), static_cast<Index>(i)) != m.end();
    CHECK(sim.el.velocity[i] == (held ? Vec3(0.2, 0.0, 0.05) : Vec3(0.2, -0.1, 0.05)));
  }
}

TEST_CASE("boundary: unbreakable groups flag their members only", "[boundary]") {
  RunConfig c = test::basic_config();
  GroupSpec g = test::face_group("grip", 0, -1, 1.2e-6, {true, true, true});
  g.breakable = false;
  GroupSpec other = test::face_group("other", 0, +1, 1.2e-6, {true, true, true});
  c.groups = {g, other};
  Simulation sim = test::make_sim(test::cubic_sample(3, 2e-6), c);
  auto* bc =
      static_cast<BoundaryStage*>(sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups)));
  const auto& m = bc->find("grip")->members;
  REQUIRE(m.size() == 9);
  for (std::size_t i = 0; i < sim.el.size(); ++i) {
    const bool in = std::find(m.begin(), m.end(), static_cast<Index>(i)) != m.end();
    CHECK(sim.unbreakable[i] == (in ? 1 : 0));
  }
}

TEST_CASE("boundary: overlapping groups warn when one of them moves", "[boundary]") {
  // Guards against: a warning for two fixed groups, none for one moving group, the wrong
  // group named as the mover, "(the later group's)" when only one moves.
  RunConfig c = test::basic_config();
  const Sample s = test::cubic_sample(3, 2e-6);
  GroupSpec fixed_a = test::face_group("fa", 0, -1, 1.2e-6, {true, true, true});
  GroupSpec fixed_b = test::face_group("fb", 1, -1, 1.2e-6, {true, true, true});
  GroupSpec moving = test::face_group("mv", 1, -1, 1.2e-6, {false, false, false});
  moving.has_velocity = true;
  moving.velocity = Vec3(0.1, 0, 0);
  GroupSpec moving2 = moving;
  moving2.name = "mv2";
  {
    Simulation sim = test::make_sim(s, c);
    CHECK(BoundaryStage(sim, {fixed_a, fixed_b}).warnings().empty());
  }
  {
    Simulation sim = test::make_sim(s, c);
    const BoundaryStage b(sim, {moving, fixed_a});
    REQUIRE(b.warnings().size() == 1);
    const std::string w = b.warnings()[0];
    INFO(w);
    CHECK_THAT(w, Catch::Contains("share 3 elements"));
    CHECK_THAT(w, Catch::Contains("there 'mv' imposes its motion and"));
  }
  {
    Simulation sim = test::make_sim(s, c);
    const BoundaryStage b(sim, {moving, moving2});
    REQUIRE(b.warnings().size() == 1);
    INFO(b.warnings()[0]);
    CHECK_THAT(b.warnings()[0],
               Catch::Contains("there 'mv2' imposes its motion (the later group's)"));
  }
}

TEST_CASE("boundary: a rotating group without has_velocity does not translate", "[boundary]") {
  // Guards against: the velocity used without has_velocity.
  RunConfig c = test::basic_config();
  GroupSpec g;
  g.name = "spin";
  g.has_rotation = true;
  g.angular_rate = 0.0;
  g.velocity = Vec3(5.0, 0, 0);  // not imposed: has_velocity is false
  c.groups = {g};
  Simulation sim = test::make_sim(test::cubic_sample(2, 2e-6), c);
  sim.add_stage(std::make_unique<BoundaryStage>(sim, c.groups));
  for (int k = 0; k < 3; ++k) sim.advance();
  for (std::size_t i = 0; i < sim.el.size(); ++i) {
    CHECK((sim.el.position[i] - sim.position0[i]).norm() < 1e-20);
    CHECK(sim.el.velocity[i].norm() < 1e-12);
  }
}

#include "core/scene/scene.hpp"

#include <array>
#include <string>
#include <vector>

#include "core/model/failure.hpp"
#include "core/scene/boundary.hpp"
#include "core/scene/indenter.hpp"
#include "core/scene/mechanical_test.hpp"
#include "core/state/error.hpp"

namespace granosim {

namespace {

// A boundary group that holds, moves or loads elements of a mechanical test's grips fights
// the test's own motion of them (a group fixing x over the whole sample read E_M = 733 GPa):
// refused. A group that only marks elements unbreakable may cover the grips.
void refuse_constrained_grips(const Simulation& sim) {
  const auto* bs = sim.find_stage<BoundaryStage>();
  const auto* test = sim.find_stage<MechanicalTestStage>();
  if (bs == nullptr || test == nullptr) return;
  std::vector<char> grip(sim.el.size(), 0);
  for (Index i : test->left()) grip[static_cast<std::size_t>(i)] = 1;
  for (Index i : test->right()) grip[static_cast<std::size_t>(i)] = 1;
  const auto any = [](const std::array<bool, 3>& a) { return a[0] || a[1] || a[2]; };
  for (std::size_t k = 0; k < bs->groups().size(); ++k) {
    const Group& g = bs->groups()[k];
    const GroupSpec& s = g.spec;
    if (!any(s.fix_translation) && !any(s.fix_rotation) && !g.prescribed() &&
        s.force == Vec3::Zero())
      continue;
    std::size_t shared = 0;
    for (Index i : g.members) shared += grip[static_cast<std::size_t>(i)];
    if (shared > 0)
      throw UserError("boundary[" + std::to_string(k) + "] (group '" + s.name + "'): it holds, " +
                      "moves or loads " + std::to_string(shared) +
                      " elements of the test's grips (test.grip_thickness at each end), whose "
                      "motion is the test's; keep its region clear of them (a group with only "
                      "breakable: false may cover them)");
  }
}

}  // namespace

void setup_scene(Simulation& sim, const ShapeSpec& shape) {
  if (!sim.config.groups.empty())
    sim.add_stage(std::make_unique<BoundaryStage>(sim, sim.config.groups));
  if (sim.config.test.kind != TestKind::none) {
    if (shape.kind != ShapeKind::cylinder || shape.radius <= 0.0)
      throw UserError("test.type: mechanical tests need a cylinder sample along x");
    sim.add_stage(std::make_unique<MechanicalTestStage>(sim, sim.config.test, shape.radius));
    refuse_constrained_grips(sim);
  }
  // Indenter contact (DESIGN.md 3.5) after the kinematic stages, before failure.
  if (sim.config.indenter.enabled)
    sim.add_stage(std::make_unique<IndenterStage>(sim, sim.config.indenter));
  // Failure criterion last: it reads the complete forces of the step (DESIGN.md 3.4).
  if (auto failure = make_failure_stage(sim)) sim.add_stage(std::move(failure));
}

}  // namespace granosim

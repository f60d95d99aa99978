#include "core/scene/scene.hpp"

#include "core/state/error.hpp"

#include "core/model/failure.hpp"
#include "core/scene/boundary.hpp"
#include "core/scene/indenter.hpp"
#include "core/scene/mechanical_test.hpp"

namespace granosim {

void setup_scene(Simulation& sim, const ShapeSpec& shape) {
  if (!sim.config.groups.empty())
    sim.add_stage(std::make_unique<BoundaryStage>(sim, sim.config.groups));
  if (sim.config.test.kind != TestKind::none) {
    if (shape.kind != ShapeKind::cylinder || shape.radius <= 0.0)
      throw UserError("test.type: mechanical tests need a cylinder sample along x");
    sim.add_stage(std::make_unique<MechanicalTestStage>(sim, sim.config.test, shape.radius));
  }
  // Indenter contact (DESIGN.md 3.5) after the kinematic stages, before failure.
  if (sim.config.indenter.enabled)
    sim.add_stage(std::make_unique<IndenterStage>(sim, sim.config.indenter));
  // Failure criterion last: it reads the complete forces of the step (DESIGN.md 3.4).
  if (auto failure = make_failure_stage(sim)) sim.add_stage(std::move(failure));
}

}  // namespace granosim

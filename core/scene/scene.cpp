#include "core/scene/scene.hpp"

#include "core/scene/boundary.hpp"

namespace granosim {

void setup_scene(Simulation& sim) {
  if (!sim.config.groups.empty())
    sim.add_stage(std::make_unique<BoundaryStage>(sim, sim.config.groups));
}

}  // namespace granosim

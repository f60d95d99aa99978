// Scene assembly: the stages a deck asks for, plugged into the one time loop.
#pragma once

#include "core/integrate/simulation.hpp"

namespace granosim {

// Add the stages the configuration asks for, in loop order: boundary groups first (they
// prescribe kinematics), then contact (indenter), then failure criteria.
// `shape` is the sample's shape (mechanical tests need the cylinder radius).
void setup_scene(Simulation& sim, const ShapeSpec& shape);

}  // namespace granosim

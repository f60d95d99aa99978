// Turn a built sample into element and beam arrays (DESIGN.md 3.1–3.2).
#pragma once

#include "core/sample/sample.hpp"
#include "core/state/config.hpp"
#include "core/state/state.hpp"

namespace granosim {

struct State {
  Elements elements;
  Beams beams;
};

// Element density = material density / sample volume fraction (so the sample mass is right);
// mass = density × 4/3 π r³, inertia = 2/5 m r². Beams from sample.bonds with stress-free
// reference data (or the saved refs of a loaded sample), radius = radius_ratio × mean radius.
State assemble(const Sample& sample, const MaterialSpec& material, const BeamSpec& beam);

}  // namespace granosim

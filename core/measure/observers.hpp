// Observers: named curve columns that only read the state (STYLE.md, DESIGN.md 5).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/integrate/simulation.hpp"

namespace granosim {

struct Column {
  std::string name;  // unit-suffixed CSV header, e.g. "time_s"
  std::function<double(const Simulation&)> value;
};

// Columns for the observer names of a deck's output.curves:
//   step, time, kinetic_energy, elastic_energy, broken_beams, critical_elements,
//   group_force:NAME (Σ force on the group's elements, x/y/z, N),
//   group_displacement:NAME (mean displacement of the group since t = 0, x/y/z, m).
// Unknown names or groups throw UserError naming output.curves.
std::vector<Column> make_columns(const std::vector<std::string>& names, const Simulation& sim);

// Elastic energy of the intact beams on the current state (serial, fixed order), J.
double elastic_energy(const Simulation& sim);

// Number of beams broken so far / elements flagged critical.
std::int64_t broken_beam_count(const Simulation& sim);
std::int64_t critical_element_count(const Simulation& sim);

}  // namespace granosim

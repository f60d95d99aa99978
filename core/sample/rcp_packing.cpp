// Random close packing (DESIGN.md 3.1) and contact bonding.
#include <cmath>
#include <sstream>

#include "core/sample/cell_grid.hpp"
#include "core/sample/sample.hpp"
#include "core/state/error.hpp"

namespace granosim {

Sample build_random(const SampleSpec& spec) {
  validate_shape(spec.shape);
  throw UserError("sample.source: random packing is not implemented yet");
}

void bond_contacts(Sample& s, double tolerance) {
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance)) {
    std::ostringstream os;
    os << "contact tolerance must be non-negative, found " << tolerance;
    throw UserError(os.str());
  }
  double mean = 0.0;
  for (double r : s.radius) mean += r;
  if (!s.radius.empty()) mean /= static_cast<double>(s.radius.size());
  const double gap = tolerance * mean;
  const double range = 2.0 * detail::max_of(s.radius) + gap;
  s.bonds = detail::find_pairs(s.position, range, [&](std::size_t i, std::size_t j, double d2) {
    const double reach = s.radius[i] + s.radius[j] + gap;
    return d2 < reach * reach;
  });
  s.beam_refs.clear();
  s.report.dropped_edges = 0;
}

}  // namespace granosim

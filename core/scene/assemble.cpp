#include "core/scene/assemble.hpp"

#include <numbers>
#include <sstream>

#include "core/state/error.hpp"

namespace granosim {

State assemble(const Sample& sample, const MaterialSpec& material, const BeamSpec& beam) {
  const std::size_t n = sample.size();
  GRANOSIM_CHECK(sample.radius.size() == n, "sample arrays differ in size");
  const double phi = sample.report.volume_fraction;
  if (!(phi > 0.0 && phi <= 1.0)) {
    std::ostringstream os;
    os << "sample: the elements fill " << phi << " of the shape's volume ("
       << sample.shape.volume() << " m^3): expected a volume fraction in (0, 1], which sets the "
       << "element density; check sample.size (or sample.radius and sample.length)";
    throw UserError(os.str());
  }
  State st;
  Elements& el = st.elements;
  el.resize(n);
  // Element density = material density / volume fraction: the sample mass is right although
  // the spheres fill only a fraction of the shape (DESIGN.md 3.1).
  const double rho = material.density / sample.report.volume_fraction;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = sample.radius[i];
    el.position[i] = sample.position[i];
    el.radius[i] = r;
    el.mass[i] = rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    el.inertia[i] = 0.4 * el.mass[i] * r * r;
    el.id[i] = static_cast<std::int64_t>(i);
    if (!sample.orientation.empty()) el.orientation[i] = sample.orientation[i];
  }
  Beams& bm = st.beams;
  bm.resize(sample.bonds.size());
  const bool saved_refs = !sample.beam_refs.empty();
  GRANOSIM_CHECK(!saved_refs || sample.beam_refs.size() == sample.bonds.size(),
                 "saved beam refs differ in count from bonds");
  for (std::size_t b = 0; b < sample.bonds.size(); ++b) {
    const Index i = sample.bonds[b][0];
    const Index j = sample.bonds[b][1];
    bm.first[b] = i;
    bm.second[b] = j;
    if (saved_refs) {
      bm.ref[b] = sample.beam_refs[b];
      bm.ref[b].radius = beam.radius_ratio * 0.5 * (el.radius[static_cast<std::size_t>(i)] +
                                                    el.radius[static_cast<std::size_t>(j)]);
    } else {
      bm.ref[b] = make_beam_ref(el, i, j, beam.radius_ratio);
    }
  }
  return st;
}

}  // namespace granosim

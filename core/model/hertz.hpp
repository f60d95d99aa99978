// Hertz contact between the rigid spherical indenter and one discrete element
// (paper section 6.1, eq. 5–7; DESIGN.md 3.5). A small pure function: the two spheres'
// centres and radii and the effective contact constants in, the force on the element out.
#pragma once

#include <cmath>

#include "core/state/types.hpp"

namespace granosim {

// Effective modulus of eq. 6: 1/E* = (1 − ν_i²)/E_i + (1 − ν_j²)/E_j, Pa.
// For the indenter, i is the indenter (diamond) and j the macroscopic material (silica).
inline double hertz_effective_modulus(double young_i, double poisson_i, double young_j,
                                      double poisson_j) {
  return 1.0 / ((1.0 - poisson_i * poisson_i) / young_i + (1.0 - poisson_j * poisson_j) / young_j);
}

// Effective radius of eq. 7: 1/R* = 1/R_i + 1/R_j, m.
inline double hertz_effective_radius(double radius_i, double radius_j) {
  return radius_i * radius_j / (radius_i + radius_j);
}

struct HertzContact {
  Vec3 force_on_element;  // N; the indenter receives −force_on_element
  double overlap;         // m, h = R_i + r_j − |x_j − x_i| (≤ 0: no contact, zero force)
};

// Eq. 5: f = 4/3 E* √(R* h³) along the centre line, pushing the element away from the
// indenter centre. Zero force when the spheres do not overlap. If the centres coincide (a
// degenerate overlap only reachable by a blow-up) the force points along −y, the indenting
// direction, so that it stays finite.
inline HertzContact hertz_contact(const Vec3& indenter_centre, double indenter_radius,
                                  const Vec3& element_centre, double element_radius,
                                  double effective_modulus, double effective_radius) {
  const Vec3 d = element_centre - indenter_centre;
  const double dist = d.norm();
  const double h = indenter_radius + element_radius - dist;
  if (!(h > 0.0)) return {Vec3::Zero(), h};
  const Vec3 n = dist > 0.0 ? Vec3(d / dist) : Vec3(-Vec3::UnitY());
  const double f = 4.0 / 3.0 * effective_modulus * std::sqrt(effective_radius * h * h * h);
  return {f * n, h};
}

// Sphere on a flat half-space (paper eq. 8 and DESIGN.md 3.5, analytic references):
// load P(δ) = 4/3 E* √R δ^{3/2} at approach δ, and contact radius a = (3PR/(4E*))^{1/3}.
inline double hertz_load(double effective_modulus, double radius, double approach) {
  if (!(approach > 0.0)) return 0.0;
  return 4.0 / 3.0 * effective_modulus * std::sqrt(radius) * std::pow(approach, 1.5);
}

inline double hertz_contact_radius(double load, double radius, double effective_modulus) {
  if (!(load > 0.0)) return 0.0;
  return std::cbrt(0.75 * load * radius / effective_modulus);
}

}  // namespace granosim

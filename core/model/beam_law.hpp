// Cohesive Euler–Bernoulli beam (paper section 2.2; DESIGN.md 3.2).
// A small pure function: the two ends' state and the beam's reference data in, loads out.
#pragma once

#include <cmath>
#include <numbers>

#include "core/state/state.hpp"
#include "core/state/types.hpp"

namespace granosim {

// Beam material: E_μ and ν_μ (ν_μ only enters G = E/(2(1+ν_μ))).
struct BeamMaterial {
  double young_modulus = 0.0;  // Pa
  double shear_modulus = 0.0;  // Pa
  static BeamMaterial from(double young_modulus, double poisson_ratio) {
    return {young_modulus, young_modulus / (2.0 * (1.0 + poisson_ratio))};
  }
};

// State of one beam end: centre position and body->world rotation matrix.
struct BeamEnd {
  Vec3 position;  // m
  Mat3 rotation;  // R_k
};

// Loads and internal quantities of one beam evaluation.
struct BeamLoads {
  Vec3 force1;          // N, on element 1 (element 2 gets -force1)
  Vec3 torque1;         // N·m, on element 1
  Vec3 torque2;         // N·m, on element 2
  double axial;         // N, N > 0 in tension
  Vec3 moment1;         // N·m, bending moment M1 at end 1 (⊥ n)
  Vec3 moment2;         // N·m, bending moment M2 at end 2
  double twist_moment;  // N·m, Mt
  double energy;        // J, elastic energy stored in the beam
};

// Section properties of a beam of radius r: A = πr², I = πr⁴/4, J = πr⁴/2.
struct Section {
  double area, inertia, polar;
  static Section of(double r);
};

// Evaluate the beam law of DESIGN.md 3.2, steps 1–5.
// Axial N = EA(L−L0)/L0; end moments M1 = (2EI/L0)(2θ1+θ2), M2 = (2EI/L0)(θ1+2θ2);
// transverse force F2 = n × (M1+M2)/L; torsion Mt = GJψ/L0.
// On the elements: f1 = N n + F2, f2 = −f1, T1 = −M1 + Mt n, T2 = −M2 − Mt n.
BeamLoads beam_loads(const BeamEnd& e1, const BeamEnd& e2, const BeamRef& ref,
                     const BeamMaterial& mat);

// Bending rotation of a beam end relative to the chord n: angle(n, e) × unit(n × e).
// Exact to round-off for every angle (series below 0.01 rad, atan2 above).
Vec3 end_rotation(const Vec3& n, const Vec3& e);

// Axial stiffness EA/L0 (N/m), used by the time-step estimate.
double axial_stiffness(const BeamRef& ref, const BeamMaterial& mat);

// ---- implementation (inline: the force loop inlines it and drops unused outputs) ----


inline Section Section::of(double r) {
  const double r2 = r * r;
  const double pi = std::numbers::pi;
  return {pi * r2, 0.25 * pi * r2 * r2, 0.5 * pi * r2 * r2};
}

namespace detail {

// atan(t)/t for |t| ≤ 0.01 by its Taylor series in t² (truncation below t¹⁰/11 ≈ 1e-21:
// exact in double). Reciprocal constants: no division in the hot path.
inline double atan_ratio_series(double t2) {
  constexpr double c3 = 1.0 / 3.0, c5 = 1.0 / 5.0, c7 = 1.0 / 7.0, c9 = 1.0 / 9.0;
  return 1.0 - t2 * (c3 - t2 * (c5 - t2 * (c7 - t2 * c9)));
}

// atan2(y, x), exact to round-off, with a cheap series for the small angles that beams see.
inline double angle_of(double y, double x) {
  if (x > 0.0 && std::abs(y) <= 0.01 * x) {
    const double t = y / x;
    return t * atan_ratio_series(t * t);
  }
  return std::atan2(y, x);
}

}  // namespace detail

[[gnu::always_inline]] inline Vec3 end_rotation(const Vec3& n, const Vec3& e) {
  const Vec3 axis = n.cross(e);
  const double s2 = axis.squaredNorm();
  const double c = n.dot(e);
  // θ = angle(n, e) · axis/|axis| with angle = atan2(|axis|, c).
  if (c > 0.0 && s2 <= 1e-4 * c * c) return axis * (detail::atan_ratio_series(s2 / (c * c)) / c);
  const double s = std::sqrt(s2);
  if (s == 0.0) return Vec3::Zero();  // e = −n: axis undefined (not reached by a sane beam)
  return axis * (std::atan2(s, c) / s);
}

inline double axial_stiffness(const BeamRef& ref, const BeamMaterial& mat) {
  return mat.young_modulus * Section::of(ref.radius).area / ref.length0;
}

[[gnu::always_inline]] inline BeamLoads beam_loads(const BeamEnd& e1, const BeamEnd& e2, const BeamRef& ref,
                     const BeamMaterial& mat) {
  const Section sec = Section::of(ref.radius);
  const double L0 = ref.length0;

  // 1. Chord.
  const Vec3 d = e2.position - e1.position;
  const double L = d.norm();
  const Vec3 n = d / L;

  // 2. Bending rotations of each end relative to the chord (θ_k ⊥ n).
  const Vec3 th1 = end_rotation(n, e1.rotation * ref.dir1);
  const Vec3 th2 = end_rotation(n, e2.rotation * ref.dir2);

  // 3. Twist from the reference perpendiculars projected on the plane ⊥ n.
  const Vec3 p1 = e1.rotation * ref.perp1;
  const Vec3 p2 = e2.rotation * ref.perp2;
  // atan2 is invariant under positive scaling of both arguments: no normalisation needed.
  const Vec3 tau1 = p1 - p1.dot(n) * n;
  const Vec3 tau2 = p2 - p2.dot(n) * n;
  const double psi = detail::angle_of(n.dot(tau1.cross(tau2)), tau1.dot(tau2));

  // 4. Internal loads.
  const double EA = mat.young_modulus * sec.area;
  const double EI = mat.young_modulus * sec.inertia;
  const double GJ = mat.shear_modulus * sec.polar;
  const double strain = (L - L0) / L0;
  const double N = EA * strain;
  const double kb = 2.0 * EI / L0;
  const Vec3 M1 = kb * (2.0 * th1 + th2);
  const Vec3 M2 = kb * (th1 + 2.0 * th2);
  const Vec3 F2 = n.cross(M1 + M2) / L;
  const double Mt = GJ * psi / L0;

  // 5. Loads on the elements.
  BeamLoads out;
  out.force1 = N * n + F2;
  out.torque1 = -M1 + Mt * n;
  out.torque2 = -M2 - Mt * n;
  out.axial = N;
  out.moment1 = M1;
  out.moment2 = M2;
  out.twist_moment = Mt;
  // U = EA L0 ε²/2 + (2EI/L0)(θ1² + θ1·θ2 + θ2²) + GJψ²/(2L0); ∂U/∂θ_k = M_k.
  out.energy = 0.5 * EA * L0 * strain * strain +
               kb * (th1.squaredNorm() + th1.dot(th2) + th2.squaredNorm()) +
               0.5 * GJ * psi * psi / L0;
  return out;
}

}  // namespace granosim

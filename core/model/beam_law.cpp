#include "core/model/beam_law.hpp"

#include <cmath>
#include <numbers>

namespace granosim {

Section Section::of(double r) {
  const double r2 = r * r;
  const double pi = std::numbers::pi;
  return {pi * r2, 0.25 * pi * r2 * r2, 0.5 * pi * r2 * r2};
}

Vec3 end_rotation(const Vec3& n, const Vec3& e) {
  const Vec3 axis = n.cross(e);
  const double s = axis.norm();
  const double c = n.dot(e);
  if (s < 1e-8) return axis / c;  // atan2(s, c)/s -> 1/c as s -> 0
  return axis * (std::atan2(s, c) / s);
}

double axial_stiffness(const BeamRef& ref, const BeamMaterial& mat) {
  return mat.young_modulus * Section::of(ref.radius).area / ref.length0;
}

BeamLoads beam_loads(const BeamEnd& e1, const BeamEnd& e2, const BeamRef& ref,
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
  const Vec3 tau1 = (p1 - p1.dot(n) * n).normalized();
  const Vec3 tau2 = (p2 - p2.dot(n) * n).normalized();
  const double psi = std::atan2(n.dot(tau1.cross(tau2)), tau1.dot(tau2));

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

// Cohesive Euler–Bernoulli beam (paper section 2.2; DESIGN.md 3.2).
// A small pure function: the two ends' state and the beam's reference data in, loads out.
#pragma once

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
// Robust for tiny angles (first-order form below 1e-8 rad).
Vec3 end_rotation(const Vec3& n, const Vec3& e);

// Axial stiffness EA/L0 (N/m), used by the time-step estimate.
double axial_stiffness(const BeamRef& ref, const BeamMaterial& mat);

}  // namespace granosim

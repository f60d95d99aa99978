// Plain configuration structs: the contract between io/ (deck loading) and core/.
// core never sees YAML; io fills these from the declared deck keys (io/schema.cpp).
// All values in SI units.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/state/types.hpp"

namespace granosim {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// ---- sample (DESIGN.md 3.1) ------------------------------------------------------------
enum class ShapeKind { box, cylinder };
struct ShapeSpec {
  ShapeKind kind = ShapeKind::box;
  Vec3 size = Vec3::Zero();  // m, box edge lengths; the box spans [0, size]
  double radius = 0.0;       // m, cylinder radius; axis x through y = z = 0
  double length = 0.0;       // m, cylinder length; spans x in [0, length]
  double volume() const;
  Vec3 lower() const;  // bounding box corners
  Vec3 upper() const;
  bool contains(const Vec3& p, double margin) const;  // sphere of radius margin inside
};

enum class SampleSource { lattice, random, file, list };
enum class LatticeKind { sc, hcp };
enum class BondingKind { cutoff, contacts, delaunay };

struct SampleSpec {
  SampleSource source = SampleSource::lattice;
  ShapeSpec shape;
  std::uint64_t seed = 1;
  // lattice
  LatticeKind lattice = LatticeKind::sc;
  double spacing = 0.0;  // m, nearest-neighbour distance of the lattice (= element diameter)
  // random close packing
  std::int64_t elements = 0;      // requested element count (0: use mean_radius)
  double mean_radius = 0.0;       // m (0: from elements)
  double radius_dispersion = 0.25;  // relative half-width of the uniform radius law
  double volume_fraction = 0.63;  // target packing fraction
  // bonding
  BondingKind bonding = BondingKind::cutoff;
  double bond_cutoff = 1.1;       // cutoff: bond centres closer than factor × (r1 + r2)
  double hull_edge_factor = 2.5;  // delaunay: drop edges longer than factor × (r1 + r2)
  // file / list
  std::string file;
  std::vector<Vec3> list_positions;
  std::vector<double> list_radii;
  std::vector<std::array<Index, 2>> list_beams;
};

// ---- material and beams -------------------------------------------------------------------
struct MaterialSpec {  // macroscopic material (Hertz contact, element density)
  double density = 2200.0;         // kg/m³
  double young_modulus = 72.5e9;   // Pa
  double poisson_ratio = 0.17;
};

struct BeamSpec {  // microscopic beam parameters
  double young_modulus = 0.0;  // Pa, E_μ
  double poisson_ratio = 0.3;  // ν_μ
  double radius_ratio = 0.0;   // beam radius / mean radius of the two elements
};

// ---- failure (DESIGN.md 3.4) --------------------------------------------------------------
enum class CriterionKind { none, hydrostatic, rankine };
enum class StressVolume { fraction, sphere };
struct FailureSpec {
  CriterionKind criterion = CriterionKind::none;
  double hydrostatic_threshold = 0.0;  // Pa, σ_f^hyd
  double rankine_threshold = 0.0;      // Pa, σ_f
  StressVolume volume = StressVolume::fraction;
  // Add the loads the stages apply at the element surface (indenter contacts, reactions of
  // the held components of face groups) to the element stress, as Love–Weber does; false:
  // the beams only, the paper's eq. 2 taken literally.
  bool contact_loads = true;
};

// ---- integrator (DESIGN.md 3.3) -----------------------------------------------------------
enum class DampingKind { none, local, beta };
struct IntegratorSpec {
  bool auto_time_step = true;
  double time_step = 0.0;  // s, used when auto_time_step is false
  double safety = 0.1;     // dt = safety × min √(m_min / k_axial)
  DampingKind damping = DampingKind::none;
  double alpha = 0.0;  // local damping coefficient in [0, 1)
  double beta = 1.0;   // beta damping, β ≥ 1 (1 = plain velocity Verlet)
  std::int64_t guard_interval = 100;  // steps between stability checks
  double max_speed = 0.0;  // m/s, runaway threshold; 0 = auto (see integrate/guard)
};

// ---- boundary conditions ------------------------------------------------------------------
enum class RegionKind { all, face, box, cylinder };
struct RegionSpec {
  RegionKind kind = RegionKind::all;
  int face_axis = 0;        // face: 0 x, 1 y, 2 z
  int face_side = -1;       // face: -1 lower face, +1 upper face of the bounding box
  double thickness = 0.0;   // m, face slab thickness (element centres within it)
  Vec3 min = Vec3::Zero();  // box corners, m
  Vec3 max = Vec3::Zero();
  Vec3 axis_point = Vec3::Zero();  // cylinder: axis through this point
  Vec3 axis = Vec3::UnitX();       // cylinder: axis direction
  double radius = 0.0;             // cylinder radius, m
};

struct GroupSpec {
  std::string name;
  RegionSpec region;
  std::array<bool, 3> fix_translation{false, false, false};  // velocity component held at 0
  std::array<bool, 3> fix_rotation{false, false, false};
  bool has_velocity = false;
  Vec3 velocity = Vec3::Zero();  // m/s, imposed on all three components
  bool has_rotation = false;
  Vec3 rotation_axis = Vec3::UnitX();  // unit, through the group centroid at t = 0
  double angular_rate = 0.0;           // rad/s about rotation_axis
  Vec3 force = Vec3::Zero();           // N, external force spread evenly on the group
  double release_time = kInfinity;     // s, after this the group is free (no BC, no force)
  // false: failure never starts in the group (DESIGN.md 3.4): its elements are never
  // critical, and no beam with both ends in such groups breaks by a beam criterion. A beam
  // that reaches the group from a critical element outside still breaks. For the whole run.
  bool breakable = true;
};

// ---- indenter (DESIGN.md 3.5) -------------------------------------------------------------
struct IndenterSpec {
  bool enabled = false;
  double radius = 10e-6;          // m
  double young_modulus = 1054e9;  // Pa
  double poisson_ratio = 0.1;
  double velocity = 0.3;          // m/s along −y
  double gap = 0.0;               // m, initial gap above the highest element top
};

// ---- stop condition -----------------------------------------------------------------------
struct StopSpec {
  std::int64_t max_steps = 1000;
  double max_time = kInfinity;    // s
  double max_travel = kInfinity;  // m, indenter travel
  double ruin_fraction = 0.0;     // stop when load < fraction × peak after cracking (0: off)
};

// ---- outputs (DESIGN.md 5) ----------------------------------------------------------------
struct OutputSpec {
  std::int64_t curve_every = 100;   // steps between CSV rows
  std::int64_t field_every = 0;     // steps between HDF5 snapshots (0: first and last only)
  std::vector<std::string> curves;  // observer names, see measure/observers.hpp
  bool fields = true;               // write HDF5 + XDMF
};

// ---- mechanical tests (DESIGN.md 3.6): cylinders along x, grips at both ends ------------
enum class TestKind { none, tensile, bending, torsion };
enum class LoadingMethod { relaxation, loading };
struct TestSpec {
  TestKind kind = TestKind::none;
  double grip_thickness = 0.0;  // m, slab of element centres at each end
  LoadingMethod method = LoadingMethod::relaxation;
  double increment = 1e-4;         // nominal strain per increment (relaxation)
  std::int64_t increments = 1;     // maximum number of increments (relaxation)
  double strain_rate = 0.0;        // 1/s, nominal strain rate (loading)
  double max_strain = 0.01;        // stop at this nominal strain
  double tolerance = 1e-4;         // relaxation: relative change and imbalance of the load
  std::int64_t check_interval = 200;      // steps between equilibrium checks
  std::int64_t max_relax_steps = 200000;  // per increment
  double stop_drop = 0.5;        // stop when stress < stop_drop × peak after the peak
  double middle_fraction = 0.5;  // central share of the length for the lateral strain
};

// ---- calibration (DESIGN.md 4) ------------------------------------------------------------
struct CalibrateSpec {
  double young_modulus = 72.5e9;  // Pa, target E_M
  double poisson_ratio = 0.17;    // target ν_M
  double strength = 50e6;         // Pa, target macroscopic tensile failure stress
  std::int64_t seeds = 4;         // independent samples (seeds sample.seed, +1, ...)
  double radius_ratio_min = 0.1;
  double radius_ratio_max = 1.5;
  double poisson_tolerance = 0.002;  // absolute, on the mean ν_M
  std::int64_t max_iterations = 12;
  bool elastic = true;               // steps 1–2 (radius ratio, E_μ); false: the deck's beam
  bool failure = false;              // also calibrate σ_f^hyd
  double threshold_min = 40e6;       // Pa, failure runs at thresholds in [min, max]
  double threshold_max = 90e6;
  std::int64_t threshold_count = 3;
  std::string output;  // YAML fragment path (empty: OUT/material.yaml)
};

struct RunConfig {
  std::string title;
  SampleSpec sample;
  MaterialSpec material;
  BeamSpec beam;
  FailureSpec failure;
  IntegratorSpec integrator;
  std::vector<GroupSpec> groups;
  IndenterSpec indenter;
  StopSpec stop;
  OutputSpec output;
  TestSpec test;
  CalibrateSpec calibrate;
  std::string deck_text;  // resolved deck, stored in outputs as metadata
};

}  // namespace granosim

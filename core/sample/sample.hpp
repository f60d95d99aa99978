// Discrete domain generation (DESIGN.md 3.1): the sample-builder interface.
// A builder fills positions and radii; a bonding method adds beams; criteria are reported.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/state/config.hpp"
#include "core/state/state.hpp"

namespace granosim {

// Geometric criteria of a discrete domain (paper section 2.2): fineness, volume fraction,
// cardinal number, isotropy.
constexpr int kRadiusBins = 10;
constexpr int kPolarBins = 6;
constexpr int kAzimuthBins = 12;

struct SampleReport {
  std::int64_t elements = 0;
  std::int64_t beams = 0;
  double volume_fraction = 0.0;    // Σ sphere volumes / shape volume
  double cardinal_mean = 0.0;      // mean beams per element (each beam counted at both ends)
  std::int64_t cardinal_min = 0;
  std::int64_t cardinal_max = 0;
  std::vector<std::int64_t> cardinal_histogram;  // [k] = elements with k beams
  Mat3 fabric = Mat3::Zero();      // ⟨n⊗n⟩ over beams
  double fabric_deviator = 0.0;    // ‖fabric − I/3‖ (Frobenius)
  double radius_mean = 0.0, radius_min = 0.0, radius_max = 0.0, radius_std = 0.0;  // m
  // Radius distribution: elements in kRadiusBins equal bins from radius_min to radius_max
  // (one bin when all radii are equal).
  std::vector<std::int64_t> radius_histogram;
  // Direction histogram (paper Fig. 3): beam directions, undirected (folded to n_y ≥ 0, y
  // the indentation axis, as scripts/plot_fabric), in kPolarBins bands of equal solid angle
  // (equal steps of n_y, the cosine of the angle to +y) times kAzimuthBins sectors of
  // atan2(n_z, n_x) from −180°; beams per bin, band-major
  // (bin = band × kAzimuthBins + sector). Density = count over the isotropic expectation
  // beams / bins: its range shows the anisotropy the fabric tensor averages out.
  std::vector<std::int64_t> direction_histogram;
  double direction_density_min = 0.0, direction_density_max = 0.0;
  double mean_overlap = 0.0;       // m, mean overlap of touching pairs (random packings)
  double max_overlap = 0.0;        // m
  std::int64_t dropped_edges = 0;  // delaunay edges dropped by the length factor
  double surface_fraction = 0.0;   // elements within one mean diameter of the shape boundary
};

struct Sample {
  ShapeSpec shape;
  std::vector<Vec3> position;  // m
  std::vector<double> radius;  // m
  std::vector<std::array<Index, 2>> bonds;  // element index pairs, i < j, sorted
  SampleReport report;
  // Only for samples loaded from a file (io/sample_file): orientations and beam reference
  // data as saved. Empty for generated samples (identity orientations, stress-free refs
  // computed at assembly). Beam radii are always recomputed from the deck's radius_ratio.
  std::vector<Quat> orientation;
  std::vector<BeamRef> beam_refs;
  std::size_t size() const { return position.size(); }
};

// Builders. Each throws UserError for impossible parameters (message names the deck key).
Sample build_lattice(const SampleSpec& spec);  // sc or hcp lattice filling the shape
Sample build_list(const SampleSpec& spec);     // explicit element and beam lists
Sample build_random(const SampleSpec& spec);   // random close packing (rcp_packing.cpp)

// Bonding methods (replace sample.bonds).
void bond_cutoff(Sample& s, double factor);           // centres closer than factor × (r1 + r2)
void bond_contacts(Sample& s, double tolerance);  // touching pairs (gap < tolerance × r̄), rattlers
                                                  // to their nearest neighbour (kRattlerReach)
void bond_delaunay(Sample& s, double hull_edge_factor);  // CGAL, the only CGAL file

// Builder + bonding as the spec says (not for source = file: io/ loads those).
Sample build_sample(const SampleSpec& spec);

// The checks build_sample makes before it builds anything (bonding parameters; the lattice's
// spacing and size; the random packing's volume fraction, dispersion, element count against
// the shape, memory), without building: throws the same UserError ("sample.KEY: ..."), so
// that a deck check finds them (io/deck names the key's place in the deck).
void check_sample_spec(const SampleSpec& spec);

// Reorder elements along a Morton (Z-order) curve; bonds are remapped and re-sorted.
void sort_spatially(Sample& s);

// Fill s.report from the sample as it is (report.dropped_edges is kept: bond_delaunay sets it).
void compute_report(Sample& s);
// Only the report's radius and direction histograms (part of compute_report; a sample file
// stores the other criteria, these are formed again when it is loaded).
void compute_histograms(Sample& s);

// The geometric criteria a random close packing must meet (DESIGN.md 3.1): volume fraction
// within kFractionTolerance of the target and mean overlap of touching pairs below
// kOverlapLimit × mean radius. One sentence per criterion missed; empty when all hold.
// (Small samples can miss them: their frictionless faces lower the attainable fraction.)
constexpr double kFractionTolerance = 0.01;
constexpr double kOverlapLimit = 0.005;
std::vector<std::string> criteria_misses(const SampleReport& r, double target_fraction);

// Throws UserError (naming sample.size, sample.radius or sample.length) unless the shape has
// positive finite dimensions.
void validate_shape(const ShapeSpec& shape);

// Unit direction (x_j − x_i)/|x_j − x_i| of every bond (i, j), in bond order; for the fabric
// plots (scripts/plot_fabric).
std::vector<Vec3> beam_directions(const Sample& s);

// Gap tolerance of bonding = contacts in build_sample, in units of the mean radius: a pair is
// in contact when its gap is below 0.5 % of r̄, the accuracy to which the packing places its
// spheres (mean overlap below 0.5 % of r̄, DESIGN.md 3.1). On the 80 000-element box of
// scripts/bench_sample the contacts alone give a cardinal number of 5.26 with no tolerance,
// 5.87 with this one and 6.84 with the 0.05 used before (which bonded near neighbours too);
// with the rattlers' bonds below, 5.89.
constexpr double kContactTolerance = 0.005;
// bonding = contacts: an element that touches no other (a rattler of the packing; 0.7 % of
// that box) is bonded to its nearest neighbour whose gap is below this many r̄, so that no
// element floats free of the sample.
constexpr double kRattlerReach = 0.5;

}  // namespace granosim

// Indentation measures (paper sections 6.3–6.6; DESIGN.md 3.5): agreement of the measured
// contact radius with Hertz, the critical loads P_f^min and P_f^max, and the Hertzian cone
// geometry from the critical elements. The analyses are pure functions on curve vectors or
// point sets (the plot and validation scripts compute the same from curves.csv);
// IndentationLog collects the curve rows during a run and `indentation_figures` turns a
// finished run into summary figures.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/integrate/simulation.hpp"
#include "core/state/types.hpp"

namespace granosim {

class IndenterStage;

// ---- (a) contact radius against Hertz (paper Fig. 13) -------------------------------------
struct ContactRadiusAgreement {
  std::size_t rows = 0;    // rows before the first critical element with contacts > 0
  std::size_t inside = 0;  // of those, rows with under ≤ hertz ≤ over
  double share = std::numeric_limits<double>::quiet_NaN();  // inside / rows (NaN: no row)
};
// All vectors are curve columns of equal length (contacts, contact_radius_under_m,
// contact_radius_over_m, hertz_radius_m, critical_elements). Rows from the first one with
// critical > 0 on are left out (Fig. 13 is the elastic part).
ContactRadiusAgreement contact_radius_agreement(const std::vector<double>& contacts,
                                                const std::vector<double>& under,
                                                const std::vector<double>& over,
                                                const std::vector<double>& hertz,
                                                const std::vector<double>& critical);

// ---- (b) critical loads (paper section 6.5, Fig. 15) --------------------------------------
// Rule. The paper's three zones are: loading (no critical element), cone (the critical count
// grows slowly while the load keeps rising) and ruin (the count grows fast and the load falls
// to zero). Hence, with `critical` the critical count of the cone region (the upper half of
// the sample: critical elements at the supported bottom face are not the cone's start):
//   P_f^min = the load on the first row with critical > 0;
//   P_f^max = the largest load on a row at or after that one: the load where the rise of the
//             cone zone ends and the ruin zone's fall begins (ties: the earliest row).
// `ended` tells whether the ruin zone was reached: some later row has a load below
// (1 − drop_fraction) × P_f^max. If not, the run stopped inside the cone zone and P_f^max is
// only a lower bound. The maximum (not a growth-rate threshold on the critical count) is used
// because it needs no tuning and is insensitive to the output interval; growth_ratio reports
// the rate check for the reader: mean critical-count growth per step after P_f^max over the
// mean growth per step in the cone zone (large in a clear ruin zone; NaN when undefined).
struct CriticalLoads {
  bool cracked = false;
  double min_force = std::numeric_limits<double>::quiet_NaN();  // N, P_f^min
  std::int64_t min_step = -1;
  std::size_t min_row = 0;
  double max_force = std::numeric_limits<double>::quiet_NaN();  // N, P_f^max
  std::int64_t max_step = -1;
  std::size_t max_row = 0;
  bool ended = false;
  double growth_ratio = std::numeric_limits<double>::quiet_NaN();
};
// The load drop below P_f^max that marks the ruin zone (10 %): critical_loads' default and
// the cone_zone_ended figure of indentation_figures.
constexpr double kRuinDrop = 0.1;
CriticalLoads critical_loads(const std::vector<double>& step, const std::vector<double>& force,
                             const std::vector<double>& critical, double drop_fraction = kRuinDrop);

// ---- (c) Hertzian cone geometry (paper Fig. 11/17, Table 5) -------------------------------
struct ConeGeometry {
  double angle_deg = std::numeric_limits<double>::quiet_NaN();         // flank to free surface
  double angle_spread_deg = std::numeric_limits<double>::quiet_NaN();  // std over sectors
  double length = std::numeric_limits<double>::quiet_NaN();            // m, along the flank
  double length_spread = std::numeric_limits<double>::quiet_NaN();     // m, std over sectors
  double surface_diameter = std::numeric_limits<double>::quiet_NaN();  // m
  double surface_diameter_spread = std::numeric_limits<double>::quiet_NaN();  // m, see below
  std::size_t points_used = 0;  // outside the contact zone (the fit's input)
  std::size_t inliers = 0;      // kept by the robust fits, all sectors
  int sectors_used = 0;         // sectors with a fit
};
// points: critical element centres; axis_point: a point of the indenter axis (its x and z
// are used; the axis is parallel to y); top_y: the free surface; contact_radius: points with
// ρ < contact_radius are the contact zone and left out; element_radius: mean element radius.
// Method: cylindrical coordinates (ρ, depth = top_y − y, azimuth) about the axis. In each of
// `sectors` equal azimuthal sectors, the flank depth = c + b ρ is fitted robustly to the points
// deeper than one element diameter (Theil–Sen slope and median intercept, then least squares
// on the points within 3 robust standard deviations, twice); sectors with fewer than 5
// inliers are skipped. The surface layer (depth ≤ one element diameter) is left out of the
// flank fit: its critical elements spread along the surface and would flatten it. Per
// sector: angle = atan(b); length = along the fitted flank, from where it meets the surface
// (or from the shallowest inlier, if that lies more than 4 element diameters further) to the
// last inlier before the first gap of more than 4 element diameters between inliers (beyond
// it lie other cracks the line happens to cross). angle and length are the medians over the
// sectors (a sector crossed by another crack system, e.g. a median crack through the axis,
// then cannot move them); the spreads are the sample standard deviations of the sector
// angles and lengths.
// Surface diameter = 2 × median, over the points within one element diameter of the surface,
// of their ρ carried along their sector's flank to depth 0 (ρ − depth/b): this removes the
// bias of the element centres lying half an element below the surface. Its spread: the
// sample standard deviation of the sectors' own diameters (2 × the median of each sector's
// carried ρ, sectors with at least 3 such points; 0 with one such sector, NaN with none).
ConeGeometry measure_cone(const std::vector<Vec3>& points, Vec3 axis_point, double top_y,
                          double contact_radius, double element_radius, int sectors);

// ---- run bookkeeping ----------------------------------------------------------------------
// Columns of the `indenter` observer recorded at every output row, plus the critical count
// of the cone region (IndenterStage::cone_critical_count: the upper half of the sample; the
// curves.csv column critical_elements counts every element).
struct IndentationCurve {
  std::vector<double> step, travel, force, contacts, over, under, hertz, critical;
};

class IndentationLog {
 public:
  void record(const Simulation& sim);  // no-op without an IndenterStage
  const IndentationCurve& curve() const { return curve_; }

 private:
  IndentationCurve curve_;
};

struct IndentationFigure {
  std::string key;  // dotted, unit-suffixed ("critical_load_end_N")
  double value;     // NaN where undefined (no crack, no cone)
  bool integer;     // a count or a step: write as an integer
};
// Summary figures of a finished indentation run, in a fixed order (empty without an
// IndenterStage): peak load, P_f^min and P_f^max (from the stage's per-step bookkeeping, the
// rule of critical_loads evaluated every step instead of every output row), whether the ruin
// zone was reached (critical_loads on the log rows, or the final load), the Hertz band share,
// and the cone geometry at P_f^max and at the end of the run. The cone uses the reference
// (t = 0) positions of the critical elements in the upper half of the sample (the bottom
// face's own cracks left out), the contact-radius over-estimate at P_f^max as the contact
// zone, the mean element radius and 8 sectors. Also the indenter axis (x, z), the top face
// and the contact radius at P_f^max, for the plot scripts.
std::vector<IndentationFigure> indentation_figures(const Simulation& sim,
                                                   const IndentationLog& log);

}  // namespace granosim

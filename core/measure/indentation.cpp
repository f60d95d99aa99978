#include "core/measure/indentation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/measure/observers.hpp"
#include "core/scene/indenter.hpp"
#include "core/state/error.hpp"

namespace granosim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
  const double hi = v[h];
  if (v.size() % 2 == 1) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h));
  return 0.5 * (lo + hi);
}

// Sample standard deviation (n − 1); 0 for one value, NaN for none.
double sample_std(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  if (v.size() == 1) return 0.0;
  const double n = static_cast<double>(v.size());
  double mean = 0.0;
  for (double a : v) mean += a / n;
  double var = 0.0;
  for (double a : v) var += (a - mean) * (a - mean);
  return std::sqrt(var / (n - 1.0));
}

struct Line {
  double intercept = kNaN;  // depth at ρ = 0
  double slope = kNaN;      // d depth / d ρ
  bool ok() const { return std::isfinite(intercept) && std::isfinite(slope); }
};

// Theil–Sen: median of the pairwise slopes, intercept = median of (y − b x). Above 1500
// points a fixed stride subsample feeds the slope (about a million pairs at most).
Line theil_sen(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  const std::size_t stride = n > 1500 ? (n + 1499) / 1500 : 1;
  std::vector<double> slopes;
  for (std::size_t i = 0; i < n; i += stride)
    for (std::size_t j = i + stride; j < n; j += stride) {
      const double dx = x[j] - x[i];
      if (dx != 0.0) slopes.push_back((y[j] - y[i]) / dx);
    }
  Line l;
  if (slopes.empty()) return l;
  l.slope = median(std::move(slopes));
  std::vector<double> c(n);
  for (std::size_t i = 0; i < n; ++i) c[i] = y[i] - l.slope * x[i];
  l.intercept = median(std::move(c));
  return l;
}

// Ordinary least squares on the points flagged in `use`.
Line least_squares(const std::vector<double>& x, const std::vector<double>& y,
                   const std::vector<char>& use) {
  double n = 0, sx = 0, sy = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (use[i]) {
      n += 1;
      sx += x[i];
      sy += y[i];
    }
  Line l;
  if (n < 2) return l;
  const double mx = sx / n, my = sy / n;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (use[i]) {
      sxx += (x[i] - mx) * (x[i] - mx);
      sxy += (x[i] - mx) * (y[i] - my);
    }
  if (!(sxx > 0.0)) return l;
  l.slope = sxy / sxx;
  l.intercept = my - l.slope * mx;
  return l;
}

// Flags the points within 3 robust standard deviations (1.4826 × median |residual|) of the
// line; `floor` keeps a noise-free set from rejecting its own round-off.
std::vector<char> inliers_of(const Line& l, const std::vector<double>& x,
                             const std::vector<double>& y, double floor) {
  std::vector<double> r(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) r[i] = std::abs(y[i] - (l.intercept + l.slope * x[i]));
  const double limit = 3.0 * std::max(1.4826 * median(r), floor);
  std::vector<char> use(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) use[i] = r[i] <= limit;
  return use;
}

}  // namespace

ContactRadiusAgreement contact_radius_agreement(const std::vector<double>& contacts,
                                                const std::vector<double>& under,
                                                const std::vector<double>& over,
                                                const std::vector<double>& hertz,
                                                const std::vector<double>& critical) {
  const std::size_t n = contacts.size();
  GRANOSIM_CHECK(under.size() == n && over.size() == n && hertz.size() == n && critical.size() == n,
                 "contact_radius_agreement: columns of different lengths");
  ContactRadiusAgreement a;
  for (std::size_t i = 0; i < n && !(critical[i] > 0.0); ++i) {
    if (!(contacts[i] > 0.0)) continue;
    ++a.rows;
    if (under[i] <= hertz[i] && hertz[i] <= over[i]) ++a.inside;
  }
  if (a.rows > 0) a.share = static_cast<double>(a.inside) / static_cast<double>(a.rows);
  return a;
}

CriticalLoads critical_loads(const std::vector<double>& step, const std::vector<double>& force,
                             const std::vector<double>& critical, double drop_fraction) {
  const std::size_t n = step.size();
  GRANOSIM_CHECK(force.size() == n && critical.size() == n,
                 "critical_loads: columns of different lengths");
  CriticalLoads c;
  std::size_t i0 = 0;
  while (i0 < n && !(critical[i0] > 0.0)) ++i0;
  if (i0 == n) return c;
  c.cracked = true;
  c.min_row = i0;
  c.min_force = force[i0];
  c.min_step = static_cast<std::int64_t>(step[i0]);
  std::size_t im = i0;
  for (std::size_t i = i0 + 1; i < n; ++i)
    if (force[i] > force[im]) im = i;
  c.max_row = im;
  c.max_force = force[im];
  c.max_step = static_cast<std::int64_t>(step[im]);
  for (std::size_t i = im + 1; i < n; ++i)
    if (force[i] < (1.0 - drop_fraction) * c.max_force) c.ended = true;
  const std::size_t last = n - 1;
  const double cone_steps = step[im] - step[i0];
  const double ruin_steps = step[last] - step[im];
  if (cone_steps > 0.0 && ruin_steps > 0.0) {
    const double cone_rate = (critical[im] - critical[i0]) / cone_steps;
    const double ruin_rate = (critical[last] - critical[im]) / ruin_steps;
    if (cone_rate > 0.0) c.growth_ratio = ruin_rate / cone_rate;
  }
  return c;
}

ConeGeometry measure_cone(const std::vector<Vec3>& points, Vec3 axis_point, double top_y,
                          double contact_radius, double element_radius, int sectors) {
  GRANOSIM_CHECK(sectors >= 1, "measure_cone: at least one sector");
  ConeGeometry g;
  const auto ns = static_cast<std::size_t>(sectors);
  std::vector<std::vector<double>> rho(ns), depth(ns);
  double rho_max = 0.0;
  for (const Vec3& p : points) {
    const double dx = p.x() - axis_point.x(), dz = p.z() - axis_point.z();
    const double r = std::hypot(dx, dz);
    if (r < contact_radius) continue;       // contact zone
    const double phi = std::atan2(dz, dx);  // (−π, π]
    auto k = static_cast<std::size_t>(
        std::floor((phi + std::numbers::pi) / (2.0 * std::numbers::pi) * sectors));
    k = std::min(k, ns - 1);
    rho[k].push_back(r);
    depth[k].push_back(top_y - p.y());
    rho_max = std::max(rho_max, r);
    ++g.points_used;
  }
  const double floor = 1e-9 * std::max(rho_max, element_radius);
  const double surface_layer = 2.0 * element_radius;  // one element diameter
  const double crack_gap = 4.0 * surface_layer;       // four element diameters

  std::vector<double> slope(ns, kNaN), angles, lengths;
  for (std::size_t k = 0; k < ns; ++k) {
    // The flank: the sector's points below the surface layer (the layer's critical
    // elements, where the ring spreads along the surface, are horizontal and would pull a
    // fit of the flank towards 0 deg; they give the surface diameter below).
    std::vector<double> x, y;
    for (std::size_t i = 0; i < rho[k].size(); ++i)
      if (depth[k][i] > surface_layer) {
        x.push_back(rho[k][i]);
        y.push_back(depth[k][i]);
      }
    if (x.size() < 5) continue;
    Line l = theil_sen(x, y);
    if (!l.ok()) continue;
    std::vector<char> use = inliers_of(l, x, y, floor);
    for (int pass = 0; pass < 2; ++pass) {
      const Line ls = least_squares(x, y, use);
      if (!ls.ok()) break;
      l = ls;
      use = inliers_of(l, x, y, floor);
    }
    const auto count = static_cast<std::size_t>(std::count(use.begin(), use.end(), 1));
    if (count < 5) continue;
    // Length along the flank direction (1, b)/√(1 + b²) in (ρ, depth): the crack is the run
    // of inliers from the shallowest one down to the first gap wider than crack_gap (beyond
    // it lie other cracks that happen to meet the line, such as the side faces' cracks), and
    // it starts at the surface, where the fitted flank crosses depth 0, when the shallowest
    // inlier is within crack_gap of that point.
    const double norm = std::sqrt(1.0 + l.slope * l.slope);
    std::vector<double> t;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (use[i]) t.push_back((x[i] + l.slope * y[i]) / norm);
    std::sort(t.begin(), t.end());
    std::size_t last = 0;
    while (last + 1 < t.size() && t[last + 1] - t[last] <= crack_gap) ++last;
    double start = t.front();
    if (l.slope > 0.0) {
      const double t_surface = -l.intercept / l.slope / norm;
      if (t_surface <= start && start - t_surface <= crack_gap) start = t_surface;
    }
    slope[k] = l.slope;
    angles.push_back(std::atan(l.slope) * 180.0 / std::numbers::pi);
    lengths.push_back(t[last] - start);
    g.inliers += count;
  }
  g.sectors_used = static_cast<int>(angles.size());
  if (angles.empty()) return g;
  // Median over sectors: a sector crossed by another crack system (a median crack through
  // the axis fills its (ρ, depth) plane with points) gives a fit of that system, not of the
  // flank; the median ignores up to half such sectors. The spread is the standard deviation
  // over all sectors, so such sectors still show in it.
  g.angle_deg = median(angles);
  g.angle_spread_deg = sample_std(angles);
  g.length = median(lengths);
  g.length_spread = sample_std(lengths);
  const double median_slope = std::tan(g.angle_deg * std::numbers::pi / 180.0);

  // Surface diameter: points within one element diameter of the surface, carried along their
  // sector's flank (or the median flank for a sector without a fit) up to depth 0.
  std::vector<double> surface, sector_diameters;
  for (std::size_t k = 0; k < ns; ++k) {
    const double b = std::isfinite(slope[k]) ? slope[k] : median_slope;
    std::vector<double> own;
    for (std::size_t i = 0; i < rho[k].size(); ++i) {
      const double dep = depth[k][i];
      if (dep > surface_layer) continue;
      own.push_back(b > 0.0 ? rho[k][i] - dep / b : rho[k][i]);
    }
    surface.insert(surface.end(), own.begin(), own.end());
    if (own.size() >= 3) sector_diameters.push_back(2.0 * median(std::move(own)));
  }
  if (!surface.empty()) g.surface_diameter = 2.0 * median(std::move(surface));
  g.surface_diameter_spread = sample_std(sector_diameters);
  return g;
}

void IndentationLog::record(const Simulation& sim) {
  const auto* st = sim.find_stage<IndenterStage>();
  if (!st) return;
  const IndenterMeasures& m = st->measures();
  curve_.step.push_back(static_cast<double>(sim.step));
  curve_.travel.push_back(m.travel);
  curve_.force.push_back(m.force);
  curve_.contacts.push_back(static_cast<double>(m.contacts));
  curve_.over.push_back(m.contact_radius_over);
  curve_.under.push_back(m.contact_radius_under);
  curve_.hertz.push_back(m.hertz_radius);
  curve_.critical.push_back(static_cast<double>(st->cone_critical_count(sim)));
}

std::vector<IndentationFigure> indentation_figures(const Simulation& sim,
                                                   const IndentationLog& log) {
  auto* st = sim.find_stage<IndenterStage>();
  if (!st) return {};
  st->sync(sim);
  const auto count = [](auto v) { return static_cast<double>(v); };
  std::vector<IndentationFigure> f;
  const IndenterMeasures& m = st->measures();
  const IndenterEvent& peak = st->peak();
  const IndenterEvent& start = st->crack_start();
  const IndenterEvent& end = st->peak_after_crack();
  f.push_back({"effective_modulus_Pa", st->effective_modulus(), false});
  f.push_back({"final_travel_m", m.travel, false});
  f.push_back({"final_force_N", m.force, false});
  f.push_back({"peak_force_N", peak.force, false});
  f.push_back({"peak_travel_m", peak.travel, false});
  f.push_back({"peak_step", count(peak.step), true});
  f.push_back({"critical_load_start_N", start.reached ? start.force : kNaN, false});
  f.push_back({"critical_load_start_step", count(start.step), true});
  f.push_back({"critical_load_start_travel_m", start.reached ? start.travel : kNaN, false});
  f.push_back({"critical_load_end_N", end.reached ? end.force : kNaN, false});
  f.push_back({"critical_load_end_step", count(end.step), true});
  f.push_back({"critical_load_end_travel_m", end.reached ? end.travel : kNaN, false});
  const IndentationCurve& c = log.curve();
  const CriticalLoads cl = critical_loads(c.step, c.force, c.critical);
  // Ruin reached: a later row (or the final state) has lost 10 % of P_f^max.
  const double ruin_load = (1.0 - kRuinDrop) * end.force;
  bool ended = end.reached && m.force < ruin_load;
  for (std::size_t i = 0; i < c.step.size() && end.reached; ++i)
    if (c.step[i] > static_cast<double>(end.step) && c.force[i] < ruin_load) ended = true;
  f.push_back({"cone_zone_ended", ended ? 1.0 : 0.0, true});
  f.push_back({"critical_growth_ratio", cl.growth_ratio, false});
  const ContactRadiusAgreement a =
      contact_radius_agreement(c.contacts, c.under, c.over, c.hertz, c.critical);
  f.push_back({"hertz_band_rows", count(a.rows), true});
  f.push_back({"hertz_band_share", a.share, false});

  double mean_radius = 0.0;
  for (double r : sim.el.radius) mean_radius += r / static_cast<double>(sim.el.size());
  f.push_back({"axis_x_m", st->start().x(), false});
  f.push_back({"axis_z_m", st->start().z(), false});
  f.push_back({"top_y_m", st->top_y(), false});
  f.push_back({"critical_load_end_contact_radius_m",
               end.reached ? end.contact_radius_over : kNaN, false});
  // The cone is fitted in the upper half of the sample only (the cone region of the
  // stage, which also starts P_f^min): a block on its support cracks at the bottom face too
  // (the support layer's in-plane hull beams, stretched by the block's lateral expansion;
  // see decks/indentation_paper.yaml), and those elements are a second crack system, not
  // outliers of the flank: they break the robust fit of whole sectors. The paper's cone
  // reaches l sin a ≈ 4 um below a 20 um block.
  const double fit_floor_y = st->cone_floor_y();
  const auto cone_at = [&](const std::string& name, std::int64_t last_step) {
    std::vector<Vec3> pts;
    std::size_t critical = 0;
    for (std::size_t i = 0; i < sim.el.size(); ++i) {
      const std::int64_t s = sim.critical_step[i];
      if (s < 0 || s > last_step) continue;
      ++critical;
      if (sim.position0[i].y() >= fit_floor_y) pts.push_back(sim.position0[i]);
    }
    const ConeGeometry g =
        measure_cone(pts, st->start(), st->top_y(), end.contact_radius_over, mean_radius, 8);
    f.push_back({name + ".critical_elements", count(critical), true});
    f.push_back({name + ".upper_half", count(pts.size()), true});
    f.push_back({name + ".points_used", count(g.points_used), true});
    f.push_back({name + ".sectors_used", count(g.sectors_used), true});
    f.push_back({name + ".angle_deg", g.angle_deg, false});
    f.push_back({name + ".angle_spread_deg", g.angle_spread_deg, false});
    f.push_back({name + ".length_m", g.length, false});
    f.push_back({name + ".length_spread_m", g.length_spread, false});
    f.push_back({name + ".surface_diameter_m", g.surface_diameter, false});
    f.push_back({name + ".surface_diameter_spread_m", g.surface_diameter_spread, false});
  };
  if (end.reached) {
    cone_at("cone_at_critical_load_end", end.step);
    cone_at("cone_at_end", sim.step);
  }
  return f;
}

}  // namespace granosim

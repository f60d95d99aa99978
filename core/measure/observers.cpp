#include "core/measure/observers.hpp"

#include "core/scene/boundary.hpp"
#include "core/scene/indenter.hpp"
#include "core/state/error.hpp"

namespace granosim {

double elastic_energy(const Simulation& sim) {
  const auto& el = sim.el;
  const auto& bm = sim.beams;
  double e = 0.0;
  for (std::size_t b = 0; b < bm.size(); ++b) {
    if (!bm.intact[b]) continue;
    const auto i = static_cast<std::size_t>(bm.first[b]);
    const auto j = static_cast<std::size_t>(bm.second[b]);
    e += beam_loads({el.position[i], el.orientation[i].toRotationMatrix()},
                    {el.position[j], el.orientation[j].toRotationMatrix()}, bm.ref[b],
                    sim.beam_material)
             .energy;
  }
  return e;
}

std::int64_t broken_beam_count(const Simulation& sim) {
  return static_cast<std::int64_t>(sim.beams.size() - sim.beams.intact_count());
}

std::int64_t critical_element_count(const Simulation& sim) {
  std::int64_t n = 0;
  for (auto s : sim.critical_step) n += (s >= 0);
  return n;
}

namespace {

const Group& group_or_throw(const Simulation& sim, const std::string& name) {
  const auto* bc = sim.find_stage<BoundaryStage>();
  const Group* g = bc ? bc->find(name) : nullptr;
  if (!g) throw UserError("output.curves: no boundary group named '" + name + "'");
  return *g;
}

}  // namespace

std::vector<Column> make_columns(const std::vector<std::string>& names, const Simulation& sim) {
  std::vector<Column> cols;
  const char* axes[3] = {"x", "y", "z"};
  for (const auto& name : names) {
    if (name == "step") {
      cols.push_back({"step", [](const Simulation& s) { return static_cast<double>(s.step); }});
    } else if (name == "time") {
      cols.push_back({"time_s", [](const Simulation& s) { return s.time; }});
    } else if (name == "kinetic_energy") {
      cols.push_back({"kinetic_energy_J", [](const Simulation& s) { return s.kinetic_energy(); }});
    } else if (name == "elastic_energy") {
      cols.push_back({"elastic_energy_J", [](const Simulation& s) { return elastic_energy(s); }});
    } else if (name == "broken_beams") {
      cols.push_back({"broken_beams", [](const Simulation& s) {
                        return static_cast<double>(broken_beam_count(s));
                      }});
    } else if (name == "critical_elements") {
      cols.push_back({"critical_elements", [](const Simulation& s) {
                        return static_cast<double>(critical_element_count(s));
                      }});
    } else if (name == "indenter") {
      // DESIGN.md 3.5 measurements of the latest force evaluation (core/scene/indenter.hpp).
      const auto* ind = sim.find_stage<IndenterStage>();
      if (!ind) throw UserError("output.curves: 'indenter' needs indenter.enabled: true");
      using M = IndenterMeasures;
      const std::pair<const char*, double (*)(const M&)> fields[] = {
          {"travel_m", [](const M& m) { return m.travel; }},
          {"force_N", [](const M& m) { return m.force; }},
          {"contacts", [](const M& m) { return static_cast<double>(m.contacts); }},
          {"contact_radius_over_m", [](const M& m) { return m.contact_radius_over; }},
          {"contact_radius_under_m", [](const M& m) { return m.contact_radius_under; }},
          {"hertz_radius_m", [](const M& m) { return m.hertz_radius; }}};
      for (const auto& [col, get] : fields)
        cols.push_back({col, [ind, get](const Simulation&) { return get(ind->measures()); }});
    } else if (name.rfind("group_force:", 0) == 0) {
      const std::string g = name.substr(12);
      const Group* grp = &group_or_throw(sim, g);
      for (int k = 0; k < 3; ++k) {
        cols.push_back({g + "_force_" + axes[k] + "_N", [grp, k](const Simulation& s) {
                          double f = 0.0;
                          for (Index i : grp->members) f += s.el.force[static_cast<std::size_t>(i)][k];
                          return f;
                        }});
      }
    } else if (name.rfind("group_displacement:", 0) == 0) {
      const std::string g = name.substr(19);
      const Group* grp = &group_or_throw(sim, g);
      for (int k = 0; k < 3; ++k) {
        cols.push_back({g + "_displacement_" + axes[k] + "_m", [grp, k](const Simulation& s) {
                          double d = 0.0;
                          for (Index i : grp->members) {
                            const auto u = static_cast<std::size_t>(i);
                            d += s.el.position[u][k] - s.position0[u][k];
                          }
                          return d / static_cast<double>(grp->members.size());
                        }});
      }
    } else {
      throw UserError("output.curves: unknown observer '" + name + "'");
    }
  }
  return cols;
}

}  // namespace granosim

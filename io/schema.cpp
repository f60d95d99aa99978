#include "io/schema.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "core/state/error.hpp"

namespace granosim {

namespace {

// One declaration per deck key. default: a value in deck syntax, "(required)" or "(none)"
// (not set). allowed: numbers/integers "(lo, hi]" optionally followed by "|word" special
// values; choices and list items "a|b|c"; tables the column names "x,y,z,r" (then a range
// after ';' for all cells). Adding a key: one line here plus one line in deck.cpp map_config.
struct KeyDecl {
  const char* path;
  KeyKind kind;
  Dimension dim;
  const char* default_value;
  const char* allowed;
  const char* doc;
};

using K = KeyKind;
using D = Dimension;

constexpr const char* kFaces = "-x|+x|-y|+y|-z|+z";
constexpr const char* kCurves =
    "step|time|kinetic_energy|elastic_energy|broken_beams|critical_elements|indenter|"
    "group_force:NAME|group_displacement:NAME";

const KeyDecl kKeys[] = {
    {"title", K::string, D::none, "\"\"", "", "run title, copied into the outputs"},
    {"include", K::string_list, D::none, "[]", "",
     "YAML fragments merged under this deck, paths relative to this file; the deck's own values "
     "win, later includes win over earlier ones"},
    // sample (DESIGN.md 3.1)
    {"sample.source", K::choice, D::none, "lattice", "lattice|random|file|list",
     "how the elements are made: regular lattice, random close packing, HDF5 sample file, "
     "explicit list"},
    {"sample.shape", K::choice, D::none, "box", "box|cylinder", "sample shape (lattice, random)"},
    {"sample.size", K::vec3, D::length, "(none)", "(0, inf)",
     "box edge lengths, the box spans [0, size] (required for shape box)"},
    {"sample.radius", K::number, D::length, "(none)", "(0, inf)",
     "cylinder radius, axis x through y = z = 0 (required for shape cylinder)"},
    {"sample.length", K::number, D::length, "(none)", "(0, inf)",
     "cylinder length, x in [0, length] (required for shape cylinder)"},
    {"sample.seed", K::integer, D::none, "1", "[0, inf)", "random seed of the sample generation"},
    {"sample.lattice", K::choice, D::none, "sc", "sc|hcp", "lattice type (source lattice)"},
    {"sample.spacing", K::number, D::length, "(none)", "(0, inf)",
     "nearest-neighbour distance = element diameter (required for source lattice)"},
    {"sample.elements", K::integer, D::none, "(none)", "[1, inf)",
     "requested element count (source random: this or mean_radius)"},
    {"sample.mean_radius", K::number, D::length, "(none)", "(0, inf)",
     "mean element radius (source random: this or elements)"},
    {"sample.radius_dispersion", K::number, D::none, "0.25", "[0, 0.9]",
     "relative half-width of the uniform radius distribution"},
    {"sample.volume_fraction", K::number, D::none, "0.63", "(0, 0.74]",
     "target packing volume fraction"},
    {"sample.bonding", K::choice, D::none, "cutoff", "cutoff|contacts|delaunay",
     "beam creation: centres closer than bond_cutoff x (r1 + r2), packing contacts, or "
     "Delaunay edges"},
    {"sample.bond_cutoff", K::number, D::none, "1.1", "[1, 3]",
     "bonding cutoff: bond when distance < factor x (r1 + r2)"},
    {"sample.hull_edge_factor", K::number, D::none, "2.5", "[1, 10]",
     "bonding delaunay: drop edges longer than factor x (r1 + r2)"},
    {"sample.file", K::string, D::none, "(none)", "",
     "HDF5 sample file, relative to the deck's directory (required for source file)"},
    {"sample.list.elements", K::number_table, D::length, "(none)", "x,y,z,r",
     "explicit elements, rows [x, y, z, radius] (required for source list)"},
    {"sample.list.beams", K::integer_table, D::none, "(none)", "i,j;[0, inf)",
     "explicit beams, rows [i, j] of element indices (source list)"},
    // material
    {"material.density", K::number, D::density, "2200", "(0, inf)",
     "macroscopic mass density (element density = density / volume fraction)"},
    {"material.young_modulus", K::number, D::pressure, "72.5e9", "(0, inf)",
     "macroscopic Young's modulus (Hertz contact with the indenter)"},
    {"material.poisson_ratio", K::number, D::none, "0.17", "[0, 0.5)",
     "macroscopic Poisson ratio (Hertz contact)"},
    // beams (DESIGN.md 3.2)
    {"beam.young_modulus", K::number, D::pressure, "(required)", "(0, inf)",
     "microscopic beam Young's modulus E_mu"},
    {"beam.poisson_ratio", K::number, D::none, "0.3", "(-1, 0.5]",
     "microscopic beam Poisson ratio, G = E / (2 (1 + nu))"},
    {"beam.radius_ratio", K::number, D::none, "(required)", "(0, 2]",
     "beam radius / mean radius of the two elements"},
    // failure (DESIGN.md 3.4)
    {"failure.criterion", K::choice, D::none, "none", "none|hydrostatic|rankine",
     "beam failure criterion"},
    {"failure.hydrostatic_threshold", K::number, D::pressure, "(none)", "(0, inf)",
     "hydrostatic stress at which an element becomes critical (required for hydrostatic)"},
    {"failure.rankine_threshold", K::number, D::pressure, "(none)", "(0, inf)",
     "equivalent beam stress at which a beam breaks (required for rankine)"},
    {"failure.volume", K::choice, D::none, "fraction", "fraction|sphere",
     "element volume in the stress: sphere volume / volume fraction, or sphere volume"},
    {"failure.contact_loads", K::boolean, D::none, "true", "",
     "element stress also sums the indenter contact forces and the reactions of face groups' "
     "held components, at the element surface (false: beams only, eq. 2 literally)"},
    // integrator (DESIGN.md 3.3)
    {"integrator.time_step", K::number, D::time, "auto", "(0, inf)|auto",
     "time step, or auto = safety x min sqrt(m / k_axial)"},
    {"integrator.safety", K::number, D::none, "0.1", "(0, 1]",
     "safety factor of the auto time step"},
    {"integrator.damping", K::choice, D::none, "none", "none|local|beta", "numerical damping"},
    {"integrator.alpha", K::number, D::none, "0", "[0, 1)",
     "local (Cundall) damping coefficient, > 0 when damping is local"},
    {"integrator.beta", K::number, D::none, "1", "[1, inf)",
     "beta damping factor (1 = plain velocity Verlet)"},
    {"integrator.guard_interval", K::integer, D::none, "100", "[1, inf)",
     "steps between stability checks"},
    {"integrator.max_speed", K::number, D::velocity, "0", "[0, inf)",
     "runaway speed threshold of the stability guard (0 = automatic)"},
    // boundary conditions
    {"boundary", K::map_list, D::none, "[]", "", "boundary-condition groups of elements"},
    {"boundary[].name", K::string, D::none, "(required)", "", "group name, unique"},
    {"boundary[].region", K::choice, D::none, "(required)", "all|face|box|cylinder",
     "which elements belong to the group (by centre)"},
    {"boundary[].face", K::choice, D::none, "(none)", kFaces,
     "face of the sample bounding box (required for region face)"},
    {"boundary[].thickness", K::number, D::length, "(none)", "(0, inf)",
     "slab thickness below the face (required for region face)"},
    {"boundary[].min", K::vec3, D::length, "(none)", "",
     "lower box corner (required for region box)"},
    {"boundary[].max", K::vec3, D::length, "(none)", "",
     "upper box corner (required for region box)"},
    {"boundary[].axis_point", K::vec3, D::length, "[0, 0, 0]", "",
     "a point on the axis (region cylinder)"},
    {"boundary[].axis", K::vec3, D::none, "[1, 0, 0]", "",
     "axis direction, normalised (region cylinder)"},
    {"boundary[].radius", K::number, D::length, "(none)", "(0, inf)",
     "cylinder radius (required for region cylinder)"},
    {"boundary[].fix", K::string_list, D::none, "[]", "x|y|z|all",
     "translation velocity components held at 0"},
    {"boundary[].fix_rotation", K::string_list, D::none, "[]", "x|y|z|all",
     "angular velocity components held at 0"},
    {"boundary[].velocity", K::vec3, D::velocity, "(none)", "",
     "imposed velocity, all three components"},
    {"boundary[].rotation_axis", K::vec3, D::none, "[1, 0, 0]", "",
     "rotation axis through the group centroid at t = 0, normalised"},
    {"boundary[].angular_rate", K::number, D::angular_velocity, "(none)", "",
     "imposed angular velocity about rotation_axis"},
    {"boundary[].force", K::vec3, D::force, "[0, 0, 0]", "",
     "external force spread evenly over the group"},
    {"boundary[].release_time", K::number, D::time, "(none)", "[0, inf]",
     "time after which the group is free (not set: never)"},
    {"boundary[].breakable", K::boolean, D::none, "true", "",
     "false: the failure criterion never starts at the group's elements (never critical; "
     "rankine: no beam between two of them breaks), for the whole run; cracks from outside "
     "still break the beams that reach them. For a support layer that stands for material "
     "beyond the model"},
    // indenter (DESIGN.md 3.5)
    {"indenter.enabled", K::boolean, D::none, "false", "", "use the spherical indenter"},
    {"indenter.radius", K::number, D::length, "10e-6", "(0, inf)", "indenter radius"},
    {"indenter.young_modulus", K::number, D::pressure, "1054e9", "(0, inf)",
     "indenter Young's modulus (diamond)"},
    {"indenter.poisson_ratio", K::number, D::none, "0.1", "(-1, 0.5]", "indenter Poisson ratio"},
    {"indenter.velocity", K::number, D::velocity, "0.3", "[0, inf)", "indenter speed along -y"},
    {"indenter.gap", K::number, D::length, "0", "[0, inf)",
     "initial gap above the highest element top"},
    // stop condition
    {"stop.max_steps", K::integer, D::none, "1000", "[1, inf)", "maximum number of steps"},
    {"stop.max_time", K::number, D::time, "(none)", "(0, inf]",
     "maximum simulated time (not set: no limit)"},
    {"stop.max_travel", K::number, D::length, "(none)", "(0, inf]",
     "maximum indenter travel (not set: no limit)"},
    {"stop.ruin_fraction", K::number, D::none, "0", "[0, 1)",
     "stop when the load falls below this fraction of its peak after cracking (0: off)"},
    // outputs (DESIGN.md 5)
    // mechanical tests (DESIGN.md 3.6)
    {"test.type", K::choice, D::none, "none", "none|tensile|bending|torsion",
     "mechanical test on a cylinder along x: grips at both ends pulled apart, bent or twisted"},
    {"test.grip_thickness", K::number, D::length, "(none)", "(0, inf)",
     "grips: element centres within this distance of each end (required for a test)"},
    {"test.method", K::choice, D::none, "relaxation", "relaxation|loading",
     "quasi-static strain increments each relaxed to equilibrium, or continuous loading"},
    {"test.increment", K::number, D::none, "1e-4", "(0, 0.1]",
     "relaxation: nominal strain per increment (surface strain for bending and torsion)"},
    {"test.increments", K::integer, D::none, "1", "[1, inf)",
     "relaxation: maximum number of increments"},
    {"test.strain_rate", K::number, D::rate, "(none)", "(0, inf)",
     "loading: nominal strain rate (required for method loading)"},
    {"test.max_strain", K::number, D::none, "0.01", "(0, 1]", "stop at this nominal strain"},
    {"test.tolerance", K::number, D::none, "1e-4", "(0, 0.1]",
     "relaxation: equilibrium when the load changes and the grips disagree by less than this"},
    {"test.check_interval", K::integer, D::none, "200", "[1, inf)",
     "steps between equilibrium checks (relaxation) or between records (loading)"},
    {"test.max_relax_steps", K::integer, D::none, "200000", "[1, inf)",
     "relaxation: step budget of one increment (not converged: reported)"},
    {"test.stop_drop", K::number, D::none, "0.5", "(0, 1)",
     "failure: stop when the stress falls below this share of its peak"},
    {"test.middle_fraction", K::number, D::none, "0.5", "(0, 1]",
     "tensile: central share of the length where the lateral strain is measured"},
    // calibration (DESIGN.md 4)
    {"calibrate.young_modulus", K::number, D::pressure, "72.5e9", "(0, inf)",
     "target macroscopic Young's modulus E_M"},
    {"calibrate.poisson_ratio", K::number, D::none, "0.17", "(-1, 0.5)",
     "target macroscopic Poisson ratio nu_M"},
    {"calibrate.strength", K::number, D::pressure, "50e6", "(0, inf)",
     "target macroscopic tensile failure stress"},
    {"calibrate.seeds", K::integer, D::none, "4", "[1, 100]",
     "independent samples: seeds sample.seed, sample.seed + 1, ... (random packings; a "
     "lattice, list or file is one sample)"},
    {"calibrate.radius_ratio_min", K::number, D::none, "0.1", "(0, 2]",
     "lower end of the radius-ratio search"},
    {"calibrate.radius_ratio_max", K::number, D::none, "1.5", "(0, 2]",
     "upper end of the radius-ratio search"},
    {"calibrate.poisson_tolerance", K::number, D::none, "0.002", "(0, 0.1]",
     "absolute tolerance on the mean nu_M"},
    {"calibrate.max_iterations", K::integer, D::none, "12", "[1, 100]",
     "maximum radius-ratio iterations"},
    {"calibrate.elastic", K::boolean, D::none, "true", "",
     "steps 1-2: fit beam.radius_ratio and beam.young_modulus (false: keep the deck's and run "
     "only the failure step)"},
    {"calibrate.failure", K::boolean, D::none, "false", "",
     "also calibrate the hydrostatic failure threshold (tensile runs to failure)"},
    {"calibrate.threshold_min", K::number, D::pressure, "40e6", "(0, inf)",
     "failure step: lowest trial threshold"},
    {"calibrate.threshold_max", K::number, D::pressure, "90e6", "(0, inf)",
     "failure step: highest trial threshold"},
    {"calibrate.threshold_count", K::integer, D::none, "3", "[2, 20]",
     "failure step: number of trial thresholds (evenly spaced)"},
    {"calibrate.output", K::string, D::none, "(none)", "",
     "YAML fragment written by calibrate (default OUT/material.yaml); a relative path is "
     "relative to the deck file that gives it (to the working directory with --set)"},
    {"output.curve_every", K::integer, D::none, "100", "[1, inf)", "steps between CSV curve rows"},
    {"output.field_every", K::integer, D::none, "0", "[0, inf)",
     "steps between HDF5 snapshots (0: first and last only)"},
    {"output.curves", K::string_list, D::none,
     "[step, time, kinetic_energy, elastic_energy, broken_beams]", kCurves,
     "curve columns; NAME is a boundary group name"},
    {"output.fields", K::boolean, D::none, "true", "", "write HDF5 fields and the XDMF sidecar"},
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

double parse_bound(const std::string& s) {
  const std::string t = trim_blanks(s);
  if (t == "inf") return std::numeric_limits<double>::infinity();
  if (t == "-inf") return -std::numeric_limits<double>::infinity();
  return std::stod(t);
}

Range parse_range(const std::string& s, const char* path) {
  Range r;
  const std::string t = trim_blanks(s);
  if (t.empty()) return r;
  const auto comma = t.find(',');
  if (t.size() < 5 || (t.front() != '(' && t.front() != '[') ||
      (t.back() != ')' && t.back() != ']') || comma == std::string::npos) {
    throw InternalError(std::string("deck key table: bad range for ") + path + ": " + s);
  }
  r.any = false;
  r.lo_open = t.front() == '(';
  r.hi_open = t.back() == ')';
  r.lo = parse_bound(t.substr(1, comma - 1));
  r.hi = parse_bound(t.substr(comma + 1, t.size() - comma - 2));
  return r;
}

std::string format_bound(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::vector<KeyInfo> build_keys() {
  std::vector<KeyInfo> keys;
  for (const KeyDecl& d : kKeys) {
    KeyInfo k;
    k.path = d.path;
    k.kind = d.kind;
    k.dim = d.dim;
    k.doc = d.doc;
    const std::string def = d.default_value;
    if (def == "(required)") {
      k.default_kind = DefaultKind::required;
    } else if (def == "(none)") {
      k.default_kind = DefaultKind::none;
    } else {
      k.default_kind = DefaultKind::value;
      k.default_text = def;
    }
    const std::string allowed = d.allowed;
    switch (d.kind) {
      case K::number:
      case K::integer:
      case K::vec3: {
        auto parts = split(allowed, '|');
        k.range = parse_range(parts[0], d.path);
        for (std::size_t i = 1; i < parts.size(); ++i) k.words.push_back(trim_blanks(parts[i]));
        break;
      }
      case K::choice:
      case K::string_list:
        if (!allowed.empty())
          for (auto& w : split(allowed, '|')) k.words.push_back(trim_blanks(w));
        break;
      case K::number_table:
      case K::integer_table: {
        const auto semi = allowed.find(';');
        for (auto& w : split(allowed.substr(0, semi), ',')) k.words.push_back(trim_blanks(w));
        if (semi != std::string::npos) k.range = parse_range(allowed.substr(semi + 1), d.path);
        break;
      }
      default:
        break;
    }
    keys.push_back(std::move(k));
  }
  return keys;
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

std::string plural_dimension(Dimension dim) {
  switch (dim) {
    case Dimension::none: return "numbers";
    case Dimension::angular_velocity: return "angular velocities (rad/s)";
    case Dimension::velocity: return "velocities (m/s)";
    case Dimension::density: return "densities (kg/m^3)";
    case Dimension::energy: return "energies (J)";
    default: return std::string(dimension_name(dim)) + "s (" + si_unit(dim) + ")";
  }
}

}  // namespace

std::string trim_blanks(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

bool Range::contains(double v) const {
  if (any) return true;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::text() const {
  if (any) return "";
  return std::string(lo_open ? "(" : "[") + format_bound(lo) + ", " + format_bound(hi) +
         (hi_open ? ")" : "]");
}

std::string KeyInfo::expected() const {
  std::string s;
  switch (kind) {
    case K::number:
      s = dimension_description(dim);
      if (!range.any) s += " in " + range.text();
      if (!words.empty()) s += " or " + join(words, " or ");
      return s;
    case K::integer:
      s = "an integer";
      if (!range.any) s += " in " + range.text();
      return s;
    case K::boolean: return "true or false";
    case K::choice: return "one of: " + join(words, ", ");
    case K::string: return "a string";
    case K::vec3:
      s = "a list of 3 " + plural_dimension(dim);
      if (!range.any) s += " in " + range.text();
      return s;
    case K::string_list:
      return words.empty() ? "a list of strings" : "a list of: " + join(words, ", ");
    case K::number_table:
      return "a list of rows [" + join(words, ", ") + "] of " + plural_dimension(dim);
    case K::integer_table:
      return "a list of rows [" + join(words, ", ") + "] of integers" +
             (range.any ? "" : " in " + range.text());
    case K::map_list: return "a list of maps";
  }
  return s;
}

const std::vector<KeyInfo>& deck_keys() {
  static const std::vector<KeyInfo> keys = build_keys();
  return keys;
}

const KeyInfo* find_key(const std::string& pattern) {
  static const std::map<std::string, const KeyInfo*> index = [] {
    std::map<std::string, const KeyInfo*> m;
    for (const KeyInfo& k : deck_keys()) m[k.path] = &k;
    return m;
  }();
  const auto it = index.find(pattern);
  return it == index.end() ? nullptr : it->second;
}

bool is_section(const std::string& pattern) {
  const std::string prefix = pattern + ".";
  for (const KeyInfo& k : deck_keys())
    if (k.path.compare(0, prefix.size(), prefix) == 0) return true;
  return false;
}

std::string schema_text() {
  std::ostringstream os;
  os << "granosim deck keys. Numbers are SI, or strings \"VALUE UNIT\" (\"72.5 GPa\", \"10 um\").\n"
        "Prefixes p n u (µ, μ) m k M G T on m, s, m/s, Pa, N, J; also cm, kg/m^3, g/cm^3, rad/s,\n"
        "deg/s. A list item of 'boundary' is written boundary[].KEY. Default '(none)': not set.\n\n";
  for (const KeyInfo& k : deck_keys()) {
    os << k.path << "\n";
    std::string type;
    switch (k.kind) {
      case K::number: type = "number"; break;
      case K::integer: type = "integer"; break;
      case K::boolean: type = "boolean"; break;
      case K::choice: type = "choice"; break;
      case K::string: type = "string"; break;
      case K::vec3: type = "vec3"; break;
      case K::string_list: type = "list of strings"; break;
      case K::number_table: type = "table of numbers"; break;
      case K::integer_table: type = "table of integers"; break;
      case K::map_list: type = "list of maps"; break;
    }
    os << "    type: " << type;
    if (k.dim != Dimension::none) os << ", " << dimension_name(k.dim) << ", unit " << si_unit(k.dim);
    os << "\n    default: "
       << (k.default_kind == DefaultKind::required ? "(required)"
           : k.default_kind == DefaultKind::none   ? "(none)"
                                                   : k.default_text)
       << "\n    allowed: " << k.expected() << "\n    " << k.doc << "\n";
  }
  return os.str();
}

}  // namespace granosim

#include "io/units.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <map>
#include <numbers>

namespace granosim {

namespace {

// SI value of one unit = mul / div (division for sub-units, so that "10 um" is exactly 1e-5).
struct UnitDef {
  Dimension dim;
  double mul = 1.0;
  double div = 1.0;
};

const std::map<std::string, UnitDef, std::less<>>& unit_table() {
  static const std::map<std::string, UnitDef, std::less<>> table = [] {
    std::map<std::string, UnitDef, std::less<>> t;
    struct Prefix {
      const char* name;
      double mul, div;
    };
    const Prefix prefixes[] = {{"p", 1, 1e12},        {"n", 1, 1e9},         {"u", 1, 1e6},
                               {"\xC2\xB5", 1, 1e6}, {"\xCE\xBC", 1, 1e6}, {"m", 1, 1e3},
                               {"k", 1e3, 1},         {"M", 1e6, 1},         {"G", 1e9, 1},
                               {"T", 1e12, 1}};
    auto add = [&](const std::string& base, Dimension dim) {
      t[base] = {dim, 1.0, 1.0};
      for (const Prefix& p : prefixes) t[p.name + base] = {dim, p.mul, p.div};
    };
    add("m", Dimension::length);
    t["cm"] = {Dimension::length, 1.0, 1e2};
    add("s", Dimension::time);
    add("m/s", Dimension::velocity);
    add("Pa", Dimension::pressure);
    add("N", Dimension::force);
    add("J", Dimension::energy);
    t["rad/s"] = {Dimension::angular_velocity, 1.0, 1.0};
    t["mrad/s"] = {Dimension::angular_velocity, 1.0, 1e3};
    t["deg/s"] = {Dimension::angular_velocity, std::numbers::pi, 180.0};
    for (const char* u : {"1/s", "/s", "s^-1"}) t[u] = {Dimension::rate, 1.0, 1.0};
    for (const char* u : {"kg/m^3", "kg/m3", "kg/m\xC2\xB3"}) t[u] = {Dimension::density, 1.0, 1.0};
    for (const char* u : {"g/cm^3", "g/cm3", "g/cm\xC2\xB3"}) t[u] = {Dimension::density, 1e3, 1.0};
    return t;
  }();
  return table;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Longest leading number of `s`; returns the count of characters used (0: none).
std::size_t leading_number(std::string_view s, double& value) {
  std::size_t start = 0;
  bool negative = false;
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) {
    negative = s[0] == '-';
    start = 1;
  }
  std::string_view rest = s.substr(start);
  if (rest == ".inf" || rest == ".Inf" || rest == ".INF") {
    value = negative ? -HUGE_VAL : HUGE_VAL;
    return s.size();
  }
  if (rest.empty() || !(std::isdigit(static_cast<unsigned char>(rest[0])) || rest[0] == '.' ||
                        rest.substr(0, 3) == "inf")) {
    return 0;
  }
  double v = 0.0;
  auto [ptr, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), v,
                                   std::chars_format::general);
  if (ec != std::errc() || std::isnan(v)) return 0;
  value = negative ? -v : v;
  return start + static_cast<std::size_t>(ptr - rest.data());
}

}  // namespace

const char* dimension_name(Dimension dim) {
  switch (dim) {
    case Dimension::none: return "number";
    case Dimension::length: return "length";
    case Dimension::time: return "time";
    case Dimension::velocity: return "velocity";
    case Dimension::pressure: return "pressure";
    case Dimension::force: return "force";
    case Dimension::density: return "density";
    case Dimension::angular_velocity: return "angular velocity";
    case Dimension::energy: return "energy";
    case Dimension::rate:
      return "rate";
  }
  return "number";
}

const char* si_unit(Dimension dim) {
  switch (dim) {
    case Dimension::none: return "";
    case Dimension::length: return "m";
    case Dimension::time: return "s";
    case Dimension::velocity: return "m/s";
    case Dimension::pressure: return "Pa";
    case Dimension::force: return "N";
    case Dimension::density: return "kg/m^3";
    case Dimension::angular_velocity: return "rad/s";
    case Dimension::energy: return "J";
    case Dimension::rate:
      return "1/s";
  }
  return "";
}

std::string dimension_description(Dimension dim) {
  if (dim == Dimension::none) return "a number";
  const std::string name = dimension_name(dim);
  const bool vowel = name[0] == 'a' || name[0] == 'e';
  return std::string(vowel ? "an " : "a ") + name + " (" + si_unit(dim) + ")";
}

std::optional<double> parse_plain_number(std::string_view text) {
  text = trim(text);
  double v = 0.0;
  const std::size_t n = leading_number(text, v);
  if (n == 0 || n != text.size()) return std::nullopt;
  return v;
}

QuantityParse parse_quantity(std::string_view text, Dimension dim) {
  QuantityParse r;
  const std::string_view t = trim(text);
  const std::string found = "'" + std::string(t) + "'";
  double v = 0.0;
  const std::size_t n = leading_number(t, v);
  if (n == 0) {
    r.error = "expected " + dimension_description(dim) + ", found " + found;
    return r;
  }
  const std::string_view unit = trim(t.substr(n));
  if (unit.empty()) {
    r.ok = true;
    r.value = v;
    return r;
  }
  if (dim == Dimension::none) {
    r.error = "expected a plain number (no unit), found " + found;
    return r;
  }
  const auto& table = unit_table();
  const auto it = table.find(unit);
  if (it == table.end()) {
    r.error = "expected " + dimension_description(dim) + ", found unknown unit '" +
              std::string(unit) + "' in " + found;
    return r;
  }
  if (it->second.dim != dim) {
    r.error = "expected " + dimension_description(dim) + ", found " + found + " (" +
              dimension_description(it->second.dim) + ")";
    return r;
  }
  r.ok = true;
  r.value = v * it->second.mul / it->second.div;
  return r;
}

}  // namespace granosim

#include "io/summary.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/state/error.hpp"
#include "io/csv.hpp"

namespace granosim {

namespace {

std::vector<std::string> split_key(const std::string& dotted) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    parts.push_back(dotted.substr(start, dot - start));
    GRANOSIM_CHECK(!parts.back().empty(), "bad summary key '" + dotted + "'");
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return parts;
}

std::string yaml_double(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  std::string s = format_double(v);
  // Keep a double recognisable as one, to YAML 1.1 readers too: 1 → 1.0, 3e-11 → 3.0e-11.
  insert_point_before_exponent(s);
  if (s.find('.') == std::string::npos) s += ".0";
  return s;
}

}  // namespace

Summary::Node& Summary::leaf(const std::string& dotted_key) {
  const auto parts = split_key(dotted_key);
  Node* n = &root_;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    GRANOSIM_CHECK(std::holds_alternative<std::monostate>(n->value),
                   "summary key '" + dotted_key + "': '" + parts[i - 1] + "' is a value");
    Node* next = nullptr;
    for (auto& c : n->children)
      if (c.key == parts[i]) next = &c;
    if (!next) {
      n->children.push_back(Node{parts[i], {}, {}});
      next = &n->children.back();
      if (i + 1 == parts.size()) next->value = 0.0;  // marks a fresh leaf
    }
    n = next;
  }
  GRANOSIM_CHECK(n->children.empty(), "summary key '" + dotted_key + "' already holds nested keys");
  return *n;
}

void Summary::set(const std::string& k, double v) { leaf(k).value = v; }
void Summary::set(const std::string& k, std::int64_t v) { leaf(k).value = v; }
void Summary::set(const std::string& k, const std::string& v) { leaf(k).value = v; }
void Summary::set(const std::string& k, bool v) { leaf(k).value = v; }
void Summary::set(const std::string& k, const std::vector<double>& v) { leaf(k).value = v; }
void Summary::set(const std::string& k, const std::vector<std::int64_t>& v) { leaf(k).value = v; }

bool Summary::has(const std::string& dotted_key) const {
  const Node* n = &root_;
  for (const auto& part : split_key(dotted_key)) {
    const Node* next = nullptr;
    for (const auto& c : n->children)
      if (c.key == part) next = &c;
    if (!next) return false;
    n = next;
  }
  return true;
}

namespace {

void emit_node(YAML::Emitter& out, const Summary::Node& node) {
  out << YAML::BeginMap;
  for (const auto& c : node.children) {
    out << YAML::Key << c.key << YAML::Value;
    std::visit(
        [&](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, std::monostate>) {
            emit_node(out, c);
          } else if constexpr (std::is_same_v<T, double>) {
            out << YAML::Value << yaml_double(v);
          } else if constexpr (std::is_same_v<T, std::int64_t>) {
            out << v;
          } else if constexpr (std::is_same_v<T, bool>) {
            out << YAML::TrueFalseBool << v;
          } else if constexpr (std::is_same_v<T, std::string>) {
            out << YAML::DoubleQuoted << v;
          } else if constexpr (std::is_same_v<T, std::vector<std::int64_t>>) {
            out << YAML::Flow << YAML::BeginSeq;
            for (std::int64_t x : v) out << x;
            out << YAML::EndSeq;
          } else {
            out << YAML::Flow << YAML::BeginSeq;
            for (double x : v) out << yaml_double(x);
            out << YAML::EndSeq;
          }
        },
        c.value);
  }
  out << YAML::EndMap;
}

}  // namespace

std::string Summary::to_yaml() const {
  YAML::Emitter out;
  if (root_.children.empty()) return "{}\n";
  emit_node(out, root_);
  GRANOSIM_CHECK(out.good(), std::string("YAML emitter: ") + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

void Summary::write(const std::string& path) const {
  const std::string text = to_yaml();
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << text;
    f.flush();
    if (!f) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw UserError(path + ": cannot write (temporary file " + tmp + ")");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);  // no temporary file left behind
    throw UserError(path + ": cannot write: " + why);
  }
}

}  // namespace granosim

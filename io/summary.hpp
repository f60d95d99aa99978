// summary.yaml (DESIGN.md 5): the measured results of a run as a small ordered key/value
// tree, written as nested YAML in insertion order. Keys are dotted paths
// ("indentation.critical_load_N"); doubles are written in the shortest form that reads
// back bit-exact (NaN as .nan, infinities as .inf / -.inf).
#pragma once

#include <concepts>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

namespace granosim {

class Summary {
 public:
  // Setting an existing key replaces its value in place (its position is kept). Using a
  // leaf as a parent or a parent as a leaf is an InternalError.
  void set(const std::string& dotted_key, double v);
  void set(const std::string& dotted_key, std::int64_t v);
  void set(const std::string& dotted_key, const std::string& v);
  void set(const std::string& dotted_key, const char* v) { set(dotted_key, std::string(v)); }
  void set(const std::string& dotted_key, bool v);
  void set(const std::string& dotted_key, const std::vector<double>& v);
  void set(const std::string& dotted_key, const std::vector<std::int64_t>& v);
  template <std::integral T>
  requires(!std::same_as<T, bool> &&
           !std::same_as<T, std::int64_t>) void set(const std::string& dotted_key, T v) {
    set(dotted_key, static_cast<std::int64_t>(v));
  }

  bool has(const std::string& dotted_key) const;
  std::string to_yaml() const;
  // Written to "PATH.tmp" and renamed. UserError "PATH: cannot write ..." on failure.
  void write(const std::string& path) const;

  using Value = std::variant<std::monostate, double, std::int64_t, std::string, bool,
                             std::vector<double>, std::vector<std::int64_t>>;
  struct Node {
    std::string key;
    Value value;  // monostate: a map (children)
    std::vector<Node> children;
  };

 private:
  Node& leaf(const std::string& dotted_key);
  Node root_;
};

}  // namespace granosim

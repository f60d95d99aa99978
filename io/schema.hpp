// The deck key registry: every key is declared once (io/schema.cpp) with its dotted path,
// kind, unit, default, allowed values and meaning. The table drives validation, defaults,
// `granosim schema` and the resolved deck text.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "io/units.hpp"

namespace granosim {

enum class KeyKind {
  number,         // a quantity of `dim` (plain SI number or "VALUE UNIT"), or one of `words`
  integer,        // whole number
  boolean,        // true / false
  choice,         // one of `words`
  string,         // free text or a file path
  vec3,           // [x, y, z], each a quantity of `dim`
  string_list,    // list of words from `words` (a word "prefix:NAME" admits any NAME)
  number_table,   // list of rows, each with columns `words`, quantities of `dim`
  integer_table,  // list of rows of integers, columns `words`
  map_list,       // list of maps; its keys are declared as "path[].key"
};

enum class DefaultKind { value, required, none };

// Closed/open interval; unbounded sides are infinite. `any` = no restriction.
struct Range {
  bool any = true;
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true;
  bool hi_open = true;
  bool contains(double v) const;
  std::string text() const;  // "(0, 1]"
};

struct KeyInfo {
  std::string path;  // "material.density", "boundary[].velocity"
  KeyKind kind = KeyKind::number;
  Dimension dim = Dimension::none;
  DefaultKind default_kind = DefaultKind::none;
  std::string default_text;  // deck syntax of the default value (default_kind value)
  Range range;                     // number, integer, tables
  std::vector<std::string> words;  // choices, list items, special words, table columns
  std::string doc;
  std::string expected() const;  // "a length (m) in (0, inf)", "one of: box, cylinder"
};

// All declared keys in declaration order (sections contiguous).
const std::vector<KeyInfo>& deck_keys();
// The key declared with exactly this pattern path (list indices written "[]"); null if none.
const KeyInfo* find_key(const std::string& pattern);
// True when some key is declared below `pattern` ("sample", "sample.list", "boundary[]").
bool is_section(const std::string& pattern);

// Every key, one block each: path, kind and unit, default, allowed values, meaning.
std::string schema_text();

// `s` without its leading and trailing blanks (spaces and tabs): how the declared allowed
// values and the deck's words are compared.
std::string trim_blanks(const std::string& s);

}  // namespace granosim

// Deck loading in four steps: read the YAML files into a tree that remembers file:line:col of
// every node (includes merged, --set overrides applied); walk the tree against the key
// registry (io/schema.cpp) into a store of typed values; fill defaults and report missing
// keys; map the store to RunConfig with the cross-key checks. Errors are collected in every
// step and thrown together at the end.
#include "io/deck.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "core/sample/sample.hpp"
#include "core/state/error.hpp"
#include "io/csv.hpp"
#include "io/schema.hpp"
#include "io/units.hpp"

namespace granosim {

namespace fs = std::filesystem;

namespace {

// ---- places and errors --------------------------------------------------------------------

struct Src {
  std::string file;  // display path of the deck file, or "--set KEY=VALUE"
  int line = 0;      // 1-based; 0: no position (command line, defaults)
  int col = 0;
  std::string place() const {
    return line > 0 ? file + ":" + std::to_string(line) + ":" + std::to_string(col) : file;
  }
};

const Src kDefaultSrc{"(default)", 0, 0};

class Errors {
 public:
  void add(const Src& at, const std::string& path, const std::string& msg) {
    list.push_back(at.place() + ": " + (path.empty() ? "" : path + ": ") + msg);
  }
  void add_raw(std::string msg) { list.push_back(std::move(msg)); }
  // A setting that is valid but has no effect in this deck: reported, not refused.
  void warn(const Src& at, const std::string& path, const std::string& msg) {
    warnings.push_back(at.place() + ": " + path + ": " + msg);
  }
  bool empty() const { return list.empty(); }
  std::vector<std::string> list;
  std::vector<std::string> warnings;
};

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// The closest candidate within edit distance 2, or "".
std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = 3;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

// ---- the source tree ----------------------------------------------------------------------

struct Tree {
  enum class Type { null, scalar, seq, map };
  Type type = Type::null;
  Src src;
  std::string text;                // scalar
  std::vector<Tree> items;         // seq
  std::vector<std::string> keys;   // map, in file order
  std::vector<Src> key_srcs;
  std::vector<Tree> values;

  int find(const std::string& k) const {
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (keys[i] == k) return static_cast<int>(i);
    return -1;
  }
  void erase(std::size_t i) {
    keys.erase(keys.begin() + static_cast<std::ptrdiff_t>(i));
    key_srcs.erase(key_srcs.begin() + static_cast<std::ptrdiff_t>(i));
    values.erase(values.begin() + static_cast<std::ptrdiff_t>(i));
  }
};

std::string describe(const Tree& t) {
  switch (t.type) {
    case Tree::Type::null: return "nothing";
    case Tree::Type::scalar: {
      std::string s = t.text.size() > 60 ? t.text.substr(0, 57) + "..." : t.text;
      return "'" + s + "'";
    }
    case Tree::Type::seq:
      return "a list of " + std::to_string(t.items.size()) +
             (t.items.size() == 1 ? " item" : " items");
    case Tree::Type::map: return "a map";
  }
  return "nothing";
}

Src mark_src(const std::string& file, const YAML::Mark& m, const Src& fallback) {
  if (m.is_null() || m.line < 0) return fallback;
  return Src{file, m.line + 1, m.column + 1};
}

// Bounds on a YAML document's tree once its aliases are expanded: an alias inside the node it
// names (`a: &x [*x]`) is an endless tree, and aliases of aliases (`b: [*a, *a]`, `c: [*b, *b]`,
// ...) double it at every level. A deck is a few hundred values nested a few levels deep.
constexpr int kMaxDepth = 64;
constexpr std::size_t kMaxValues = 1000000;
struct Budget {
  std::size_t values = 0;
  bool exceeded = false;
  const std::string* text = nullptr;  // the document's source, to check its quoted scalars
};

// yaml-cpp takes a quoted scalar that is never closed as running to the end of the file (the
// keys after it silently become its text): a quoted scalar starting at byte `pos` of `text`
// must have its closing quote.
bool quote_closed(const std::string& text, std::size_t pos) {
  const char q = text[pos];
  for (std::size_t k = pos + 1; k < text.size(); ++k) {
    if (q == '"' && text[k] == '\\') {
      ++k;  // an escape: the next character is part of the text
    } else if (text[k] == q) {
      if (q == '\'' && k + 1 < text.size() && text[k + 1] == '\'') {
        ++k;  // '' is a quote inside a single-quoted scalar
      } else {
        return true;
      }
    }
  }
  return false;
}

void check_quotes(const YAML::Node& n, const Src& src, const std::string& path, Errors& e,
                  const Budget& budget) {
  if (budget.text == nullptr || !n.IsScalar() || n.Tag() != "!") return;
  const YAML::Mark m = n.Mark();
  if (m.is_null() || m.pos < 0) return;
  const auto pos = static_cast<std::size_t>(m.pos);
  if (pos >= budget.text->size()) return;
  const char q = (*budget.text)[pos];
  if ((q == '"' || q == '\'') && !quote_closed(*budget.text, pos))
    e.add(src, path,
          std::string("expected a closing ") + q + " for the quoted text that starts here, " +
              "found the end of the file");
}

Tree convert_node(const YAML::Node& n, const std::string& file, const Src& parent,
                  const std::string& path, Errors& e, Budget& budget, int depth);

// `text`: the source the node was parsed from, when it is a file's (its quotes are checked).
Tree convert(const YAML::Node& n, const std::string& file, const Src& parent,
             const std::string& path, Errors& e, const std::string* text = nullptr) {
  Budget budget;
  budget.text = text;
  return convert_node(n, file, parent, path, e, budget, 0);
}

Tree convert_node(const YAML::Node& n, const std::string& file, const Src& parent,
                  const std::string& path, Errors& e, Budget& budget, int depth) {
  Tree t;
  t.src = mark_src(file, n.Mark(), parent);
  if (budget.exceeded) return t;
  if (depth > kMaxDepth || ++budget.values > kMaxValues) {
    budget.exceeded = true;
    e.add(t.src, path.size() > 60 ? path.substr(0, 57) + "..." : path,
          depth > kMaxDepth
              ? "expected values nested at most " + std::to_string(kMaxDepth) +
                    " levels deep, found deeper nesting (an alias used inside the node it names?)"
              : "expected at most " + std::to_string(kMaxValues) +
                    " values in a deck, found more (aliases that repeat aliases?)");
    return t;
  }
  switch (n.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null: t.type = Tree::Type::null; break;
    case YAML::NodeType::Scalar:
      t.type = Tree::Type::scalar;
      t.text = n.Scalar();
      check_quotes(n, t.src, path, e, budget);
      break;
    case YAML::NodeType::Sequence: {
      t.type = Tree::Type::seq;
      std::size_t i = 0;
      for (const auto& item : n) {
        t.items.push_back(convert_node(item, file, t.src, path + "[" + std::to_string(i) + "]", e,
                                       budget, depth + 1));
        ++i;
      }
      break;
    }
    case YAML::NodeType::Map:
      t.type = Tree::Type::map;
      for (auto it = n.begin(); it != n.end(); ++it) {
        const Src ks = mark_src(file, it->first.Mark(), t.src);
        if (it->first.IsNull()) {
          e.add(ks, path,
                "expected a plain key, found a null key ('null', '~' or nothing): quote it to "
                "use it as a name");
          continue;
        }
        if (!it->first.IsScalar()) {
          e.add(ks, path, "expected a plain key, found a complex key");
          continue;
        }
        check_quotes(it->first, ks, path, e, budget);
        const std::string key = it->first.Scalar();
        const std::string kp = path.empty() ? key : path + "." + key;
        if (t.find(key) >= 0) {
          e.add(ks, kp, "duplicate key");
          continue;
        }
        t.keys.push_back(key);
        t.key_srcs.push_back(ks);
        t.values.push_back(convert_node(it->second, file, ks, kp, e, budget, depth + 1));
        // yaml-cpp marks an empty value at the next token: point at its key instead.
        if (t.values.back().type == Tree::Type::null) t.values.back().src = ks;
      }
      break;
  }
  return t;
}

void set_src(Tree& t, const Src& s) {
  t.src = s;
  for (auto& i : t.items) set_src(i, s);
  for (auto& k : t.key_srcs) k = s;
  for (auto& v : t.values) set_src(v, s);
}

// Deep merge: maps merge key by key, anything else in `over` replaces `base`.
Tree merge(Tree base, const Tree& over) {
  if (base.type != Tree::Type::map || over.type != Tree::Type::map) return over;
  for (std::size_t i = 0; i < over.keys.size(); ++i) {
    const int j = base.find(over.keys[i]);
    if (j < 0) {
      base.keys.push_back(over.keys[i]);
      base.key_srcs.push_back(over.key_srcs[i]);
      base.values.push_back(over.values[i]);
    } else if (base.values[j].type == Tree::Type::map && over.values[i].type == Tree::Type::map) {
      base.values[j] = merge(std::move(base.values[j]), over.values[i]);
    } else {
      base.values[j] = over.values[i];
      base.key_srcs[j] = over.key_srcs[i];
    }
  }
  base.src = over.src;
  return base;
}

// ---- reading files and includes -----------------------------------------------------------

std::string canonical_name(const fs::path& p) {
  std::error_code ec;
  fs::path c = fs::weakly_canonical(p, ec);
  if (ec) c = fs::absolute(p, ec).lexically_normal();
  return c.string();
}

struct Loader {
  explicit Loader(Errors& e) : errors(e) {}
  Errors& errors;
  bool fatal = false;  // a file could not be read or parsed: stop after this stage
  std::vector<std::string> stack;          // canonical paths of the files being read
  std::vector<std::string> display_stack;  // their display paths

  // `from`: the include entry naming this file (null for the deck itself).
  std::optional<Tree> load(const std::string& display, const Src* from, const std::string& path) {
    std::ifstream in(display);
    std::error_code ec;
    if (!in || fs::is_directory(display, ec)) {
      if (from == nullptr) {
        errors.add_raw(display + ": cannot open deck");
      } else {
        errors.add(*from, path,
                   "expected an existing YAML file, found '" + display + "' (cannot open it)");
      }
      fatal = fatal || from == nullptr;
      return std::nullopt;
    }
    YAML::Node node;
    std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    // A UTF-8 byte-order mark (some editors write one) is not part of the deck. yaml-cpp skips
    // it but counts its positions from after it, so the quote check below would read the
    // text 3 bytes off: a valid quoted value refused, an unclosed quote let through.
    if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
    try {
      const std::vector<YAML::Node> docs = YAML::LoadAll(text);
      if (!docs.empty()) node = docs[0];
      // A second document would be ignored: a deck is one map (an empty one after a
      // trailing '---' is harmless).
      for (std::size_t k = 1; k < docs.size(); ++k) {
        if (docs[k].IsNull()) continue;
        errors.add(mark_src(display, docs[k].Mark(), Src{display, 1, 1}), "",
                   "expected one YAML document, found another one (after '---')");
        break;
      }
    } catch (const YAML::Exception& x) {
      errors.add(Src{display, x.mark.line + 1, x.mark.column + 1}, "",
                 "YAML syntax error: " + x.msg);
      fatal = true;
      return std::nullopt;
    }
    const Src root_src{display, 1, 1};
    Tree t = convert(node, display, root_src, "", errors, &text);
    if (t.type == Tree::Type::null) {
      t.type = Tree::Type::map;
      t.src = root_src;
    }
    if (t.type != Tree::Type::map) {
      errors.add(t.src, "", "expected a map of deck keys at the top level, found " + describe(t));
      fatal = fatal || from == nullptr;
      return std::nullopt;
    }
    t.src = root_src;

    Tree merged;
    merged.type = Tree::Type::map;
    merged.src = root_src;
    const int inc = t.find("include");
    if (inc >= 0) {
      const Tree list = t.values[static_cast<std::size_t>(inc)];
      t.erase(static_cast<std::size_t>(inc));
      std::vector<std::pair<std::string, Src>> files;
      std::vector<std::string> paths;
      if (list.type == Tree::Type::scalar) {
        files.emplace_back(list.text, list.src);
        paths.push_back("include");
      } else if (list.type == Tree::Type::seq) {
        for (std::size_t i = 0; i < list.items.size(); ++i) {
          const std::string ip = "include[" + std::to_string(i) + "]";
          if (list.items[i].type != Tree::Type::scalar) {
            errors.add(list.items[i].src, ip,
                       "expected a file path, found " + describe(list.items[i]));
            continue;
          }
          files.emplace_back(list.items[i].text, list.items[i].src);
          paths.push_back(ip);
        }
      } else if (list.type == Tree::Type::map) {
        errors.add(list.src, "include", "expected a list of file paths, found a map");
      }
      stack.push_back(canonical_name(display));
      display_stack.push_back(display);
      for (std::size_t i = 0; i < files.size(); ++i) {
        const fs::path full = fs::path(display).parent_path() / files[i].first;
        const std::string disp = full.lexically_normal().string();
        const std::string canon = canonical_name(full);
        if (std::find(stack.begin(), stack.end(), canon) != stack.end()) {
          errors.add(files[i].second, paths[i],
                     "include cycle: " + join(display_stack, " -> ") + " -> " + disp);
          continue;
        }
        if (auto sub = load(disp, &files[i].second, paths[i])) {
          merged = merge(std::move(merged), *sub);
        }
      }
      stack.pop_back();
      display_stack.pop_back();
    }
    return merge(std::move(merged), t);
  }
};

// ---- --set overrides ------------------------------------------------------------------------

void apply_override(Tree& root, const std::string& text, Errors& e) {
  // Shown on one line: a value's line breaks as \n.
  std::string shown;
  for (const char c : text) shown += c == '\n' ? std::string("\\n") : std::string(1, c);
  const Src s{"--set " + shown, 0, 0};
  const auto eq = text.find('=');
  const std::string key = eq == std::string::npos ? "" : trim_blanks(text.substr(0, eq));
  if (key.empty()) {
    e.add(s, "", "expected KEY=VALUE, found '" + text + "'");
    return;
  }
  const std::string value = trim_blanks(text.substr(eq + 1));

  // Segments: a map key (name) or a list index (name empty).
  struct Seg {
    std::string name;
    std::size_t index = 0;
  };
  std::vector<Seg> segs;
  std::string part;
  bool ok = true;
  // An empty segment (sample..spacing, a leading or trailing dot) is not a key path.
  if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos ||
      key.find(".[") != std::string::npos)
    ok = false;
  for (std::size_t i = 0; i <= key.size() && ok; ++i) {
    const char c = i < key.size() ? key[i] : '.';
    if (c == '.' || c == '[') {
      if (!part.empty()) segs.push_back({part, 0});
      part.clear();
      if (c == '[') {
        const auto close = key.find(']', i);
        std::size_t idx = 0;
        const char* b = key.data() + i + 1;
        const char* en = key.data() + (close == std::string::npos ? i + 1 : close);
        auto [p, ec] = std::from_chars(b, en, idx);
        if (close == std::string::npos || ec != std::errc() || p != en) {
          ok = false;
          break;
        }
        segs.push_back({"", idx});
        i = close;
        if (i + 1 < key.size() && key[i + 1] == '.') {
          ++i;
        } else if (i + 1 < key.size() && key[i + 1] != '[') {
          ok = false;  // boundary[0]name: a name must follow a '.'
          break;
        }
      }
    } else {
      part += c;
    }
  }
  if (!ok || segs.empty() || segs[0].name.empty()) {
    e.add(s, "", "expected KEY.PATH=VALUE with KEY.PATH like sample.size or boundary[0].velocity, "
                 "found '" + key + "'");
    return;
  }

  // A value that opens a quote and never closes it is a typo, not text that starts with a
  // quote (yaml-cpp fails on it, and such text would be kept as written).
  if (!value.empty() && (value.front() == '"' || value.front() == '\'') &&
      !quote_closed(value, 0)) {
    e.add(s, key,
          std::string("expected a closing ") + value.front() +
              " for the quoted text that starts the value, found the end of the value");
    return;
  }
  // An empty value restores the key's default, as an empty value in a deck does; said, since
  // an unset shell variable (--set stop.max_steps=$N) gives it too.
  if (value.empty())
    e.warn(s, key,
           "empty value: the key takes its default (granosim schema lists it), not the "
           "deck's value");
  // The value is YAML ("[0, -1 m/s, 0]", "{enabled: true}"); text that YAML reads as something
  // else than intended ("run: two") or cannot read stays a plain string.
  Tree v;
  try {
    v = convert(YAML::Load(value), s.file, s, key, e, &value);
    if (v.type == Tree::Type::map && value.front() != '{') throw YAML::Exception({}, "");
  } catch (const YAML::Exception&) {
    v = Tree{};
    v.type = Tree::Type::scalar;
    v.text = value;
  }
  set_src(v, s);

  Tree* node = &root;
  std::string at;
  for (std::size_t k = 0; k < segs.size(); ++k) {
    const bool last = k + 1 == segs.size();
    const Seg& seg = segs[k];
    if (!seg.name.empty()) {
      if (node->type == Tree::Type::null) {
        node->type = Tree::Type::map;
        node->src = s;
      }
      if (node->type != Tree::Type::map) {
        e.add(s, at, "expected a map to set '" + seg.name + "' in, found " + describe(*node));
        return;
      }
      at += (at.empty() ? "" : ".") + seg.name;
      int j = node->find(seg.name);
      if (j < 0) {
        node->keys.push_back(seg.name);
        node->key_srcs.push_back(s);
        Tree empty;
        empty.src = s;
        node->values.push_back(empty);
        j = static_cast<int>(node->keys.size()) - 1;
      }
      const auto ju = static_cast<std::size_t>(j);
      if (last) {
        node->values[ju] = v;
        node->key_srcs[ju] = s;
        return;
      }
      node = &node->values[ju];
    } else {
      at += "[" + std::to_string(seg.index) + "]";
      if (node->type != Tree::Type::seq || seg.index >= node->items.size()) {
        e.add(s, at, "expected an existing list item, found " + describe(*node));
        return;
      }
      if (last) {
        node->items[seg.index] = v;
        return;
      }
      node = &node->items[seg.index];
    }
  }
}

// ---- typed values -------------------------------------------------------------------------

struct Value {
  Src src;
  bool is_default = false;
  double number = 0.0;
  std::string word;  // choice, string, or a special word of a number key ("auto")
  std::int64_t integer = 0;
  bool boolean = false;
  Vec3 vec = Vec3::Zero();
  std::vector<std::string> strings;
  std::vector<std::vector<double>> rows;
  std::vector<Src> item_srcs;  // list items and table rows
  std::vector<std::size_t> row_index;  // each kept table row's index in the deck's list
};

// Pattern path of a resolved path: "boundary[2].min" -> "boundary[].min".
std::string to_pattern(const std::string& resolved) {
  std::string out;
  for (std::size_t i = 0; i < resolved.size(); ++i) {
    if (resolved[i] == '[') {
      const auto close = resolved.find(']', i);
      out += "[]";
      i = close;
    } else {
      out += resolved[i];
    }
  }
  return out;
}

struct Store {
  std::map<std::string, Value> values;
  std::set<std::string> failed;             // keys (or sections) with an error already reported
  std::map<std::string, Src> sections;      // "" (root), "sample", "boundary[0]", ...
  std::map<std::string, std::size_t> list_sizes;

  const Value* get(const std::string& p) const {
    const auto it = values.find(p);
    return it == values.end() ? nullptr : &it->second;
  }
  bool present(const std::string& p) const { return values.count(p) > 0 || failed.count(p) > 0; }
  bool given(const std::string& p) const {  // written in the deck (not a default)
    const Value* v = get(p);
    return v != nullptr && !v->is_default;
  }
  bool under_failed(const std::string& p) const {
    for (std::size_t i = 0; i < p.size(); ++i)
      if ((p[i] == '.' || p[i] == '[') && failed.count(p.substr(0, i))) return true;
    return failed.count(p) > 0;
  }
  Src parent_src(const std::string& p) const {
    std::string q = p;
    while (!q.empty()) {
      const auto cut = q.find_last_of(".[");
      q = cut == std::string::npos ? "" : q.substr(0, cut);
      const auto it = sections.find(q);
      if (it != sections.end()) return it->second;
    }
    return sections.at("");
  }
  // Where to report a problem about key p: its value, else its parent map.
  Src where(const std::string& p) const {
    const Value* v = get(p);
    return v != nullptr && !v->is_default ? v->src : parent_src(p);
  }
};

bool in_list(const std::vector<std::string>& words, const std::string& w) {
  return std::find(words.begin(), words.end(), w) != words.end();
}

// One number (scalar `t`) of dimension `dim` within `range`; "" or the error text.
std::string number_cell(const Tree& t, Dimension dim, const Range& range,
                        const std::string& expected, double& out) {
  if (t.type != Tree::Type::scalar) return "expected " + expected + ", found " + describe(t);
  const QuantityParse q = parse_quantity(t.text, dim);
  if (!q.ok) return q.error;
  // A key without a declared range takes finite numbers only (a range may admit inf).
  if (range.any && !std::isfinite(q.value))
    return "expected " + expected + " (a finite number), found " + describe(t);
  if (!range.contains(q.value)) return "expected " + expected + ", found " + describe(t);
  out = q.value;
  return "";
}

std::string integer_cell(const Tree& t, const Range& range, const std::string& expected,
                         std::int64_t& out) {
  const std::string fail = "expected " + expected + ", found " + describe(t);
  if (t.type != Tree::Type::scalar) return fail;
  const std::string s = trim_blanks(t.text);
  std::int64_t v = 0;
  const char* b = s.data() + (s.size() > 1 && s[0] == '+' ? 1 : 0);
  auto [p, ec] = std::from_chars(b, s.data() + s.size(), v);
  if (ec == std::errc::result_out_of_range && p == s.data() + s.size())
    return fail +
           " (beyond the whole numbers a deck can hold, -9223372036854775808 to "
           "9223372036854775807)";
  if (ec != std::errc() || p != s.data() + s.size()) {
    const auto d = parse_plain_number(s);  // accept 1e6 and 1000.0
    if (d && std::isfinite(*d) && std::floor(*d) == *d && std::fabs(*d) > 9.0e15)
      return fail +
             " (in scientific notation at most 9e15, the range where a double holds "
             "every integer; write the digits for more)";
    if (!d || !std::isfinite(*d) || std::floor(*d) != *d) return fail;
    v = static_cast<std::int64_t>(*d);
  }
  if (!range.contains(static_cast<double>(v))) return fail;
  out = v;
  return "";
}

// Parses the value of key `k` at resolved path `path`; reports errors; false on error.
bool parse_value(const KeyInfo& k, const Tree& t, const std::string& path, Errors& e,
                 Value& out) {
  const std::string expected = k.expected();
  auto fail = [&](const Src& at, const std::string& p, const std::string& msg) {
    e.add(at, p, msg);
    return false;
  };
  const std::string found = "expected " + expected + ", found " + describe(t);
  switch (k.kind) {
    case KeyKind::number: {
      if (t.type == Tree::Type::scalar && in_list(k.words, trim_blanks(t.text))) {
        out.word = trim_blanks(t.text);
        return true;
      }
      const std::string err = number_cell(t, k.dim, k.range, expected, out.number);
      return err.empty() ? true : fail(t.src, path, err);
    }
    case KeyKind::integer: {
      const std::string err = integer_cell(t, k.range, expected, out.integer);
      return err.empty() ? true : fail(t.src, path, err);
    }
    case KeyKind::boolean: {
      static const std::vector<std::string> yes{"true", "True", "TRUE", "yes", "Yes", "YES",
                                                "on", "On", "ON"};
      static const std::vector<std::string> no{"false", "False", "FALSE", "no", "No", "NO",
                                               "off", "Off", "OFF"};
      if (t.type == Tree::Type::scalar && in_list(yes, t.text)) {
        out.boolean = true;
        return true;
      }
      if (t.type == Tree::Type::scalar && in_list(no, t.text)) {
        out.boolean = false;
        return true;
      }
      return fail(t.src, path, found);
    }
    case KeyKind::choice: {
      if (t.type == Tree::Type::scalar && in_list(k.words, t.text)) {
        out.word = t.text;
        return true;
      }
      std::string msg = found;
      if (t.type == Tree::Type::scalar) {
        const std::string near = closest(t.text, k.words);
        if (!near.empty()) msg += " (did you mean '" + near + "'?)";
      }
      return fail(t.src, path, msg);
    }
    case KeyKind::string:
      if (t.type != Tree::Type::scalar) return fail(t.src, path, found);
      out.word = t.text;
      return true;
    case KeyKind::vec3: {
      if (t.type != Tree::Type::seq || t.items.size() != 3) return fail(t.src, path, found);
      bool ok = true;
      std::string cell_expected = dimension_description(k.dim);
      if (!k.range.any) cell_expected += " in " + k.range.text();
      for (int i = 0; i < 3; ++i) {
        const Tree& c = t.items[static_cast<std::size_t>(i)];
        const std::string err = number_cell(c, k.dim, k.range, cell_expected, out.vec[i]);
        if (!err.empty()) ok = fail(c.src, path + "[" + std::to_string(i) + "]", err);
      }
      return ok;
    }
    case KeyKind::string_list: {
      std::vector<const Tree*> items;
      if (t.type == Tree::Type::scalar) {
        items.push_back(&t);
      } else if (t.type == Tree::Type::seq) {
        for (const Tree& i : t.items) items.push_back(&i);
      } else {
        return fail(t.src, path, found);
      }
      bool ok = true;
      for (std::size_t i = 0; i < items.size(); ++i) {
        const Tree& it = *items[i];
        const std::string ip = path + "[" + std::to_string(i) + "]";
        if (it.type != Tree::Type::scalar) {
          ok = fail(it.src, ip, "expected a string, found " + describe(it));
          continue;
        }
        bool allowed = k.words.empty() || in_list(k.words, it.text);
        for (const std::string& w : k.words) {
          const auto colon = w.find(':');
          if (colon != std::string::npos && it.text.size() > colon + 1 &&
              it.text.compare(0, colon + 1, w, 0, colon + 1) == 0)
            allowed = true;
        }
        if (!allowed) {
          std::string msg = "expected one of: " + join(k.words, ", ") + ", found " + describe(it);
          const std::string near = closest(it.text, k.words);
          if (!near.empty()) msg += " (did you mean '" + near + "'?)";
          ok = fail(it.src, ip, msg);
          continue;
        }
        out.strings.push_back(it.text);
        out.item_srcs.push_back(it.src);
      }
      return ok;
    }
    case KeyKind::number_table:
    case KeyKind::integer_table: {
      if (t.type != Tree::Type::seq) return fail(t.src, path, found);
      const std::size_t cols = k.words.size();
      const bool integers = k.kind == KeyKind::integer_table;
      std::string cell_expected = integers ? "an integer" : dimension_description(k.dim);
      if (!k.range.any) cell_expected += " in " + k.range.text();
      bool ok = true;
      int reported = 0;
      for (std::size_t r = 0; r < t.items.size() && reported < 20; ++r) {
        const Tree& row = t.items[r];
        const std::string rp = path + "[" + std::to_string(r) + "]";
        if (row.type != Tree::Type::seq || row.items.size() != cols) {
          ok = fail(row.src, rp,
                    "expected a row [" + join(k.words, ", ") + "], found " + describe(row));
          ++reported;
          continue;
        }
        std::vector<double> vals(cols);
        bool row_ok = true;
        for (std::size_t c = 0; c < cols; ++c) {
          std::string err;
          if (integers) {
            std::int64_t iv = 0;
            err = integer_cell(row.items[c], k.range, cell_expected, iv);
            vals[c] = static_cast<double>(iv);
          } else {
            err = number_cell(row.items[c], k.dim, k.range, cell_expected, vals[c]);
          }
          if (!err.empty()) {
            row_ok = ok = fail(row.items[c].src, rp + "[" + std::to_string(c) + "]", err);
            ++reported;
          }
        }
        if (row_ok) {
          out.rows.push_back(std::move(vals));
          out.item_srcs.push_back(row.src);
          out.row_index.push_back(r);  // a bad row is left out: name the others by their own index
        }
      }
      return ok;
    }
    case KeyKind::map_list: break;
  }
  return fail(t.src, path, found);
}

// Names directly below a pattern prefix ("" -> title, sample, ...; "sample." -> source, ...).
std::vector<std::string> child_names(const std::string& prefix) {
  std::vector<std::string> names;
  for (const KeyInfo& k : deck_keys()) {
    if (k.path.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = k.path.substr(prefix.size());
    const std::string name = rest.substr(0, rest.find_first_of(".["));
    if (!name.empty() && !in_list(names, name)) names.push_back(name);
  }
  return names;
}

void walk(const Tree& map, const std::string& pat_prefix, const std::string& res_prefix,
          Store& st, Errors& e) {
  for (std::size_t i = 0; i < map.keys.size(); ++i) {
    const std::string& key = map.keys[i];
    const Tree& v = map.values[i];
    const std::string pattern = pat_prefix + key;
    const std::string resolved = res_prefix + key;
    if (pattern == "include") {
      e.add(map.key_srcs[i], resolved, "include is only allowed in deck files");
      continue;
    }
    if (const KeyInfo* k = find_key(pattern)) {
      if (k->kind == KeyKind::map_list) {
        if (v.type == Tree::Type::null) continue;
        if (v.type != Tree::Type::seq) {
          e.add(v.src, resolved, "expected a list of maps, found " + describe(v));
          st.failed.insert(resolved);
          continue;
        }
        st.list_sizes[resolved] = v.items.size();
        Value list_value;
        list_value.src = v.src;
        st.values[resolved] = list_value;
        for (std::size_t j = 0; j < v.items.size(); ++j) {
          const Tree& item = v.items[j];
          const std::string rp = resolved + "[" + std::to_string(j) + "]";
          st.sections[rp] = item.src;
          if (item.type != Tree::Type::map) {
            e.add(item.src, rp, "expected a map of keys (" + join(child_names(pattern + "[]."), ", ") +
                                    "), found " + describe(item));
            st.failed.insert(rp);
            continue;
          }
          walk(item, pattern + "[].", rp + ".", st, e);
        }
        continue;
      }
      const bool word_none = k->default_kind == DefaultKind::none && v.type == Tree::Type::scalar &&
                             v.text == "none" && k->kind == KeyKind::number;
      if (v.type == Tree::Type::null || word_none) {
        if (k->default_kind == DefaultKind::required) {
          e.add(v.src, resolved, "expected " + k->expected() + ", found nothing");
          st.failed.insert(resolved);
        }
        continue;
      }
      Value val;
      val.src = v.src;
      const bool ok = parse_value(*k, v, resolved, e, val);
      // A table keeps its good rows, so that the cross-row checks still run on them.
      if (ok || k->kind == KeyKind::number_table || k->kind == KeyKind::integer_table)
        st.values[resolved] = std::move(val);
      if (!ok) st.failed.insert(resolved);
      continue;
    }
    if (is_section(pattern)) {
      if (v.type == Tree::Type::null) continue;
      if (v.type != Tree::Type::map) {
        e.add(v.src, resolved,
              "expected a map of keys (" + join(child_names(pattern + "."), ", ") + "), found " +
                  describe(v));
        st.failed.insert(resolved);
        continue;
      }
      st.sections[resolved] = v.src;
      walk(v, pattern + ".", resolved + ".", st, e);
      continue;
    }
    const std::vector<std::string> siblings = child_names(pat_prefix);
    const std::string near = closest(key, siblings);
    e.add(map.key_srcs[i], resolved,
          near.empty() ? "unknown key; expected one of: " + join(siblings, ", ")
                       : "unknown key (did you mean '" + near + "'?)");
  }
}

Value parse_default(const KeyInfo& k) {
  Errors e;
  Value v;
  v.src = kDefaultSrc;
  v.is_default = true;
  Tree t;
  try {
    t = convert(YAML::Load(k.default_text), kDefaultSrc.file, kDefaultSrc, k.path, e);
  } catch (const YAML::Exception&) {
    throw InternalError("deck key table: default of " + k.path + " is not YAML");
  }
  set_src(t, kDefaultSrc);
  if (!parse_value(k, t, k.path, e, v) || !e.empty())
    throw InternalError("deck key table: bad default for " + k.path + ": " + join(e.list, "; "));
  return v;
}

// The parsed defaults of all keys, built once (thread-safe static initialisation).
const Value& default_value(const KeyInfo& k) {
  static const std::map<std::string, Value> defaults = [] {
    std::map<std::string, Value> m;
    for (const KeyInfo& key : deck_keys())
      if (key.default_kind == DefaultKind::value && key.kind != KeyKind::map_list &&
          key.path != "include")
        m.emplace(key.path, parse_default(key));
    return m;
  }();
  return defaults.at(k.path);
}

void fill_one(const KeyInfo& k, const std::string& resolved, Store& st, Errors& e) {
  if (st.present(resolved) || st.under_failed(resolved)) return;
  switch (k.default_kind) {
    case DefaultKind::value: st.values[resolved] = default_value(k); break;
    case DefaultKind::required:
      e.add(st.parent_src(resolved), resolved,
            "missing required key: expected " + k.expected() + ", found nothing");
      break;
    case DefaultKind::none: break;
  }
}

void fill_defaults(Store& st, Errors& e) {
  for (const KeyInfo& k : deck_keys()) {
    if (k.path == "include") continue;
    if (k.kind == KeyKind::map_list) {
      if (!st.present(k.path)) {
        Value empty;
        empty.src = kDefaultSrc;
        empty.is_default = true;
        st.values[k.path] = empty;
        st.list_sizes[k.path] = 0;
      }
      continue;
    }
    const auto pos = k.path.find("[]");
    if (pos == std::string::npos) {
      fill_one(k, k.path, st, e);
      continue;
    }
    const std::string list = k.path.substr(0, pos);
    const std::size_t n = st.list_sizes.count(list) ? st.list_sizes.at(list) : 0;
    for (std::size_t j = 0; j < n; ++j)
      fill_one(k, list + "[" + std::to_string(j) + "]" + k.path.substr(pos + 2), st, e);
  }
}

std::string number_text(double v);

// ---- mapping to RunConfig --------------------------------------------------------------------

template <class E>
E pick(const std::string& word, std::initializer_list<std::pair<const char*, E>> table) {
  for (const auto& [name, value] : table)
    if (word == name) return value;
  return table.begin()->second;
}

class Reader {
 public:
  Reader(Store& st, Errors& e) : st_(st), e_(e) {}
  const Value* get(const std::string& p) const { return st_.get(p); }
  double num(const std::string& p, double unset = 0.0) const {
    const Value* v = get(p);
    return v != nullptr && v->word.empty() ? v->number : unset;
  }
  std::int64_t integer(const std::string& p) const {
    const Value* v = get(p);
    return v != nullptr ? v->integer : 0;
  }
  bool flag(const std::string& p, bool unset = false) const {
    const Value* v = get(p);
    return v != nullptr ? v->boolean : unset;
  }
  std::string word(const std::string& p) const {
    const Value* v = get(p);
    return v != nullptr ? v->word : "";
  }
  Vec3 vec(const std::string& p, const Vec3& unset = Vec3::Zero()) const {
    const Value* v = get(p);
    return v != nullptr ? v->vec : unset;
  }
  std::vector<std::string> strings(const std::string& p) const {
    const Value* v = get(p);
    return v != nullptr ? v->strings : std::vector<std::string>{};
  }
  bool has(const std::string& p) const { return get(p) != nullptr; }
  bool present(const std::string& p) const { return st_.present(p); }
  bool given(const std::string& p) const { return st_.given(p); }
  bool failed(const std::string& p) const { return st_.under_failed(p); }
  Src where(const std::string& p) const { return st_.where(p); }

  // Reports `key` missing when `because` has the value that needs it.
  void require(const std::string& key, const std::string& because) const {
    // Nothing to say when the key's section did not read (its error is reported).
    if (present(key) || failed(because) || word(because).empty()) return;
    const KeyInfo* k = find_key(to_pattern(key));
    e_.add(where(because), key,
           "expected " + (k ? k->expected() : std::string("a value")) + " (required when " +
               because + " is " + word(because) + "), found nothing");
  }
  void error(const std::string& at_key, const std::string& key, const std::string& msg) const {
    e_.add(where(at_key), key, msg);
  }
  void error_at(const Src& at, const std::string& key, const std::string& msg) const {
    e_.add(at, key, msg);
  }
  // Key given in the deck (or an include, or --set) although `because` makes it unused.
  void unused(const std::string& key, const std::string& why) const {
    if (given(key)) e_.warn(where(key), key, "has no effect: " + why);
  }
  void warn(const std::string& key, const std::string& msg) const { e_.warn(where(key), key, msg); }

  // A path to write: resolved like existing_file, but it need not exist.
  std::string output_path(const std::string& p) const {
    const Value* v = get(p);
    if (v == nullptr || v->word.empty()) return "";
    fs::path base;
    if (v->src.line > 0) base = fs::path(v->src.file).parent_path();
    std::error_code ec;
    return fs::absolute(base / v->word, ec).lexically_normal().string();
  }

  // A file path key: resolved against the directory of the deck file it is written in (the
  // working directory for --set), made absolute; it must exist.
  std::string existing_file(const std::string& p) {
    auto it = st_.values.find(p);
    if (it == st_.values.end() || it->second.word.empty()) return "";
    Value& v = it->second;
    fs::path base;
    if (v.src.line > 0) base = fs::path(v.src.file).parent_path();
    std::error_code ec;
    const fs::path full = fs::absolute(base / v.word, ec).lexically_normal();
    if (!fs::is_regular_file(full, ec)) {
      const bool there = fs::exists(full, ec);
      e_.add(v.src, p,
             "expected an existing file, found '" + v.word + "' (" +
                 (!there ? "no such file: "
                         : fs::is_directory(full, ec) ? "a directory: " : "not a regular file: ") +
                 full.string() + ")");
      return v.word;
    }
    v.word = full.string();
    return v.word;
  }

 private:
  Store& st_;
  Errors& e_;
};

std::string vec_text(const Vec3& v) {
  std::ostringstream os;
  os << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return os.str();
}

// A unit direction from key p (reports a zero vector).
Vec3 direction(const Reader& r, const std::string& p, const Vec3& fallback) {
  const Vec3 v = r.vec(p, fallback);
  const double n = v.norm();
  if (!(n > 0.0) || !std::isfinite(n)) {
    r.error(p, p, "expected a nonzero direction, found " + vec_text(v));
    return fallback;
  }
  return v / n;
}

std::array<bool, 3> components(const std::vector<std::string>& words) {
  std::array<bool, 3> out{false, false, false};
  for (const std::string& w : words) {
    if (w == "all") out = {true, true, true};
    if (w == "x") out[0] = true;
    if (w == "y") out[1] = true;
    if (w == "z") out[2] = true;
  }
  return out;
}

void map_sample(Reader& r, SampleSpec& s) {
  s.source = pick(r.word("sample.source"), {std::pair{"lattice", SampleSource::lattice},
                                            {"random", SampleSource::random},
                                            {"file", SampleSource::file},
                                            {"list", SampleSource::list}});
  s.shape.kind = pick(r.word("sample.shape"),
                      {std::pair{"box", ShapeKind::box}, {"cylinder", ShapeKind::cylinder}});
  s.shape.size = r.vec("sample.size");
  s.shape.radius = r.num("sample.radius");
  s.shape.length = r.num("sample.length");
  s.seed = static_cast<std::uint64_t>(r.integer("sample.seed"));
  s.lattice = pick(r.word("sample.lattice"),
                   {std::pair{"sc", LatticeKind::sc}, {"hcp", LatticeKind::hcp}});
  s.spacing = r.num("sample.spacing");
  s.elements = r.integer("sample.elements");
  s.mean_radius = r.num("sample.mean_radius");
  s.radius_dispersion = r.num("sample.radius_dispersion");
  s.volume_fraction = r.num("sample.volume_fraction");
  s.bonding = pick(r.word("sample.bonding"), {std::pair{"cutoff", BondingKind::cutoff},
                                              {"contacts", BondingKind::contacts},
                                              {"delaunay", BondingKind::delaunay}});
  s.bond_cutoff = r.num("sample.bond_cutoff");
  s.hull_edge_factor = r.num("sample.hull_edge_factor");
  s.file = r.existing_file("sample.file");
  if (const Value* v = r.get("sample.list.elements")) {
    for (std::size_t i = 0; i < v->rows.size(); ++i) {
      const auto& row = v->rows[i];
      s.list_positions.emplace_back(row[0], row[1], row[2]);
      s.list_radii.push_back(row[3]);
      if (!(row[3] > 0.0))
        r.error_at(v->item_srcs[i],
                   "sample.list.elements[" + std::to_string(v->row_index[i]) + "][3]",
                   "expected a radius > 0, found " + number_text(row[3]));
    }
  }
  const bool check_beams = s.source == SampleSource::list && !r.failed("sample.list.elements");
  const Value* beams = check_beams ? r.get("sample.list.beams") : nullptr;
  if (const Value* v = beams) {
    const auto n = static_cast<double>(s.list_positions.size());
    for (std::size_t i = 0; i < v->rows.size(); ++i) {
      const auto& row = v->rows[i];
      const std::string p = "sample.list.beams[" + std::to_string(v->row_index[i]) + "]";
      if (!(row[0] < n) || !(row[1] < n)) {
        r.error_at(v->item_srcs[i], p,
                   "expected element indices in [0, " + std::to_string(s.list_positions.size()) +
                       "), found [" + std::to_string(static_cast<long long>(row[0])) + ", " +
                       std::to_string(static_cast<long long>(row[1])) + "]");
      } else if (row[0] == row[1]) {
        r.error_at(v->item_srcs[i], p,
                   "expected two different elements, found [" +
                       std::to_string(static_cast<long long>(row[0])) + ", " +
                       std::to_string(static_cast<long long>(row[1])) + "]");
      }
      s.list_beams.push_back({static_cast<Index>(row[0]), static_cast<Index>(row[1])});
    }
  }

  const bool generated = s.source == SampleSource::lattice || s.source == SampleSource::random;
  if (generated && s.shape.kind == ShapeKind::box) r.require("sample.size", "sample.shape");
  if (generated && s.shape.kind == ShapeKind::cylinder) {
    r.require("sample.radius", "sample.shape");
    r.require("sample.length", "sample.shape");
  }
  // A list sample's shape gives its volume fraction, hence the element density (DESIGN.md 3.1).
  if (s.source == SampleSource::list && s.shape.kind == ShapeKind::box)
    r.require("sample.size", "sample.source");
  if (s.source == SampleSource::list && s.shape.kind == ShapeKind::cylinder) {
    r.require("sample.radius", "sample.source");
    r.require("sample.length", "sample.source");
  }
  if (s.source == SampleSource::lattice) r.require("sample.spacing", "sample.source");
  if (s.source == SampleSource::random) {
    const bool has_n = r.present("sample.elements"), has_r = r.present("sample.mean_radius");
    if (!has_n && !has_r) {
      r.error("sample.source", "sample.elements",
              "expected sample.elements or sample.mean_radius (required when sample.source is "
              "random), found neither");
    } else if (r.has("sample.elements") && r.has("sample.mean_radius")) {
      r.error("sample.mean_radius", "sample.mean_radius",
              "contradictory settings: expected sample.elements or sample.mean_radius, found both");
    }
  }
  if (s.source == SampleSource::file) r.require("sample.file", "sample.source");
  if (s.source == SampleSource::list) r.require("sample.list.elements", "sample.source");
  // A sample file holds the sample whole (shape, elements, beams, the seed that made it): the
  // keys that would make one do nothing beside it (a deck written for generation, pointed at
  // a file).
  if (s.source == SampleSource::file)
    for (const char* k :
         {"sample.shape", "sample.size", "sample.radius", "sample.length", "sample.seed",
          "sample.lattice", "sample.spacing", "sample.elements", "sample.mean_radius",
          "sample.radius_dispersion", "sample.volume_fraction", "sample.bonding",
          "sample.bond_cutoff", "sample.hull_edge_factor"})
      r.unused(k, "the sample (shape, elements, beams) comes from sample.file");
  // A lattice's cutoff at exactly a neighbour shell (in units of the spacing, the elements'
  // diameter) bonds that shell or not by round-off.
  if (s.source == SampleSource::lattice && s.bonding == BondingKind::cutoff) {
    const std::vector<double> shells =
        s.lattice == LatticeKind::sc
            ? std::vector<double>{1.0, std::sqrt(2.0), std::sqrt(3.0), 2.0}
            : std::vector<double>{1.0, std::sqrt(2.0), std::sqrt(8.0 / 3.0), std::sqrt(3.0), 2.0};
    for (double shell : shells)
      if (std::abs(s.bond_cutoff - shell) <= 1e-9 * shell)
        r.warn("sample.bond_cutoff",
               "a cutoff of exactly a neighbour distance of the lattice (" + number_text(shell) +
                   " x the spacing) bonds those neighbours or not by round-off; take a value "
                   "between two shells (e.g. 1.05)");
  }
}

void map_groups(Reader& r, const Store& st, std::vector<GroupSpec>& groups) {
  const std::size_t n = st.list_sizes.count("boundary") ? st.list_sizes.at("boundary") : 0;
  std::map<std::string, std::size_t> seen;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string item = "boundary[" + std::to_string(i) + "]";
    if (r.failed(item)) continue;
    const std::string p = item + ".";
    GroupSpec g;
    g.name = r.word(p + "name");
    // A name becomes part of CSV column names (group_force:NAME → NAME_force_x_N) and of
    // summary keys: letters, digits, '_' and '-' only.
    const bool plain_name =
        !g.name.empty() && std::all_of(g.name.begin(), g.name.end(), [](char ch) {
          return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
        });
    if (r.has(p + "name") && !plain_name)
      r.error(p + "name", p + "name",
              "expected a name of letters, digits, '_' and '-' (it names CSV columns), found '" +
                  g.name + "'");
    if (r.has(p + "name")) {
      const auto [it, fresh] = seen.emplace(g.name, i);
      if (!fresh)
        r.error(p + "name", p + "name",
                "contradictory settings: expected a unique group name, found '" + g.name +
                    "' again (also boundary[" + std::to_string(it->second) + "].name)");
    }
    RegionSpec& reg = g.region;
    reg.kind = pick(r.word(p + "region"), {std::pair{"all", RegionKind::all},
                                           {"face", RegionKind::face},
                                           {"box", RegionKind::box},
                                           {"cylinder", RegionKind::cylinder}});
    const std::string face = r.word(p + "face");
    if (face.size() == 2) {
      reg.face_side = face[0] == '-' ? -1 : 1;
      reg.face_axis = face[1] - 'x';
    }
    reg.thickness = r.num(p + "thickness");
    reg.min = r.vec(p + "min");
    reg.max = r.vec(p + "max");
    reg.axis_point = r.vec(p + "axis_point");
    reg.radius = r.num(p + "radius");
    if (r.has(p + "region")) {
      if (reg.kind == RegionKind::face) {
        r.require(p + "face", p + "region");
        r.require(p + "thickness", p + "region");
      } else if (reg.kind == RegionKind::box) {
        r.require(p + "min", p + "region");
        r.require(p + "max", p + "region");
        if (r.has(p + "min") && r.has(p + "max") &&
            !(reg.min.array() < reg.max.array()).all())
          r.error(p + "max", p + "max",
                  "contradictory settings: expected max > min in every component, found min " +
                      vec_text(reg.min) + ", max " + vec_text(reg.max));
      } else if (reg.kind == RegionKind::cylinder) {
        r.require(p + "radius", p + "region");
        reg.axis = direction(r, p + "axis", Vec3::UnitX());
      }
    }
    g.fix_translation = components(r.strings(p + "fix"));
    g.fix_rotation = components(r.strings(p + "fix_rotation"));
    g.has_velocity = r.has(p + "velocity");
    g.velocity = r.vec(p + "velocity");
    g.has_rotation = r.has(p + "angular_rate");
    g.angular_rate = r.num(p + "angular_rate");
    if (g.has_rotation) g.rotation_axis = direction(r, p + "rotation_axis", Vec3::UnitX());
    g.force = r.vec(p + "force");
    g.release_time = r.num(p + "release_time", kInfinity);
    g.breakable = r.flag(p + "breakable", true);

    auto conflict = [&](bool imposed, const std::array<bool, 3>& fixed, const char* what,
                        const char* fix_key) {
      std::string comps;
      for (int c = 0; c < 3; ++c)
        if (fixed[static_cast<std::size_t>(c)]) comps += std::string(comps.empty() ? "" : ", ") + "xyz"[c];
      if (imposed && !comps.empty())
        r.error(p + what, p + what,
                std::string("contradictory settings: ") + what +
                    " imposes all three components, found " + fix_key + " on " + comps +
                    " too (expected one of " + what + " or " + fix_key + " per component)");
    };
    conflict(g.has_velocity, g.fix_translation, "velocity", "fix");
    conflict(g.has_rotation, g.fix_rotation, "angular_rate", "fix_rotation");
    groups.push_back(std::move(g));
  }
}

// What the sample builder would refuse (check_sample_spec), found when the deck is read:
// `granosim check` reports it at the place of the key the builder names, before a run has
// started or built anything.
void check_buildable(const Reader& r, const SampleSpec& s) {
  if (s.source == SampleSource::file) return;  // io/sample_file checks the file when it loads
  try {
    check_sample_spec(s);
  } catch (const UserError& e) {
    const std::string msg = e.what();
    const std::size_t colon = msg.find(": ");
    std::string key = colon == std::string::npos ? "" : msg.substr(0, colon);
    if (key.rfind("sample.", 0) != 0 || key.find(' ') != std::string::npos) key.clear();
    const std::string text = key.empty() ? msg : msg.substr(colon + 2);
    if (key.empty()) key = "sample";
    r.error(key, key, text);  // at the key's place, or its section's when not in the deck
  }
}

RunConfig map_config(Store& st, Errors& e, DeckUse use) {
  Reader r(st, e);
  RunConfig c;
  c.title = r.word("title");
  map_sample(r, c.sample);
  // Only on a deck without other errors: a key that failed to read holds no value to check.
  if (e.list.empty()) check_buildable(r, c.sample);

  MaterialSpec& m = c.material;
  m.density = r.num("material.density");
  m.young_modulus = r.num("material.young_modulus");
  m.poisson_ratio = r.num("material.poisson_ratio");

  BeamSpec& b = c.beam;
  b.young_modulus = r.num("beam.young_modulus");
  b.poisson_ratio = r.num("beam.poisson_ratio");
  b.radius_ratio = r.num("beam.radius_ratio");

  FailureSpec& f = c.failure;
  f.criterion = pick(r.word("failure.criterion"), {std::pair{"none", CriterionKind::none},
                                                   {"hydrostatic", CriterionKind::hydrostatic},
                                                   {"rankine", CriterionKind::rankine}});
  f.hydrostatic_threshold = r.num("failure.hydrostatic_threshold");
  f.rankine_threshold = r.num("failure.rankine_threshold");
  f.volume = pick(r.word("failure.volume"),
                  {std::pair{"fraction", StressVolume::fraction}, {"sphere", StressVolume::sphere}});
  f.contact_loads = r.flag("failure.contact_loads", true);
  // `calibrate` sets the criterion and threshold of each of its runs (DeckUse).
  if (f.criterion == CriterionKind::hydrostatic && use != DeckUse::calibrate)
    r.require("failure.hydrostatic_threshold", "failure.criterion");
  if (f.criterion == CriterionKind::rankine && use != DeckUse::calibrate)
    r.require("failure.rankine_threshold", "failure.criterion");
  // A threshold without a criterion: most likely a forgotten failure.criterion, and a run in
  // which nothing can break.
  if (f.criterion == CriterionKind::none && !r.given("failure.criterion"))
    for (const char* k : {"failure.hydrostatic_threshold", "failure.rankine_threshold"})
      r.unused(k, "failure.criterion is none (its default): nothing breaks in this run");

  IntegratorSpec& in = c.integrator;
  in.auto_time_step = r.word("integrator.time_step") == "auto";
  in.time_step = r.num("integrator.time_step");
  in.safety = r.num("integrator.safety");
  in.damping = pick(r.word("integrator.damping"), {std::pair{"none", DampingKind::none},
                                                   {"local", DampingKind::local},
                                                   {"beta", DampingKind::beta}});
  in.alpha = r.num("integrator.alpha");
  in.beta = r.num("integrator.beta");
  in.guard_interval = r.integer("integrator.guard_interval");
  in.max_speed = r.num("integrator.max_speed");
  if (in.damping == DampingKind::local && in.alpha == 0.0 && !r.failed("integrator.alpha"))
    r.error(r.given("integrator.alpha") ? "integrator.alpha" : "integrator.damping",
            "integrator.alpha",
            "contradictory settings: integrator.damping is local, expected alpha in (0, 1), "
            "found 0");
  if (in.damping != DampingKind::local)
    r.unused("integrator.alpha", "it is the local damping's factor, and integrator.damping is " +
                                     r.word("integrator.damping"));
  if (in.damping != DampingKind::beta)
    r.unused("integrator.beta", "it is the beta damping's factor, and integrator.damping is " +
                                    r.word("integrator.damping"));

  map_groups(r, st, c.groups);

  IndenterSpec& id = c.indenter;
  id.enabled = r.flag("indenter.enabled");
  id.radius = r.num("indenter.radius");
  id.young_modulus = r.num("indenter.young_modulus");
  id.poisson_ratio = r.num("indenter.poisson_ratio");
  id.velocity = r.num("indenter.velocity");
  id.gap = r.num("indenter.gap");

  StopSpec& sp = c.stop;
  sp.max_steps = r.integer("stop.max_steps");
  sp.max_time = r.num("stop.max_time", kInfinity);
  sp.max_travel = r.num("stop.max_travel", kInfinity);
  sp.ruin_fraction = r.num("stop.ruin_fraction");
  if (!id.enabled)
    for (const char* k : {"stop.max_travel", "stop.ruin_fraction"})
      r.unused(k, "it stops on the indenter's travel or load, and indenter.enabled is false");

  TestSpec& t = c.test;
  t.kind = pick(r.word("test.type"), {std::pair{"none", TestKind::none},
                                      {"tensile", TestKind::tensile},
                                      {"bending", TestKind::bending},
                                      {"torsion", TestKind::torsion}});
  t.grip_thickness = r.num("test.grip_thickness");
  t.method = pick(r.word("test.method"), {std::pair{"relaxation", LoadingMethod::relaxation},
                                          {"loading", LoadingMethod::loading}});
  t.increment = r.num("test.increment");
  t.increments = r.integer("test.increments");
  t.strain_rate = r.num("test.strain_rate");
  t.max_strain = r.num("test.max_strain");
  t.tolerance = r.num("test.tolerance");
  t.check_interval = r.integer("test.check_interval");
  t.max_relax_steps = r.integer("test.max_relax_steps");
  t.stop_drop = r.num("test.stop_drop");
  t.middle_fraction = r.num("test.middle_fraction");
  if (t.kind != TestKind::none) {
    r.require("test.grip_thickness", "test.type");
    if (c.sample.shape.kind != ShapeKind::cylinder && c.sample.source != SampleSource::file)
      r.error("test.type", "sample.shape",
              "contradictory settings: test.type " + r.word("test.type") +
                  " needs a cylinder along x, found shape " + r.word("sample.shape"));
    // Grips that meet leave no sample to test (a sample file's length is known only once it
    // is read: MechanicalTestStage checks the gauge section then).
    const double length = c.sample.shape.length;
    if (c.sample.source != SampleSource::file && c.sample.shape.kind == ShapeKind::cylinder &&
        length > 0.0 && 2.0 * t.grip_thickness >= length) {
      std::ostringstream os;
      os << "contradictory settings: expected two grips thinner than half of sample.length ("
         << length << " m), found " << t.grip_thickness
         << " m each: no sample is left between them";
      r.error("test.grip_thickness", "test.grip_thickness", os.str());
    }
  }
  if (t.method == LoadingMethod::loading) r.require("test.strain_rate", "test.method");

  CalibrateSpec& cb = c.calibrate;
  cb.young_modulus = r.num("calibrate.young_modulus");
  cb.poisson_ratio = r.num("calibrate.poisson_ratio");
  cb.strength = r.num("calibrate.strength");
  cb.seeds = r.integer("calibrate.seeds");
  cb.radius_ratio_min = r.num("calibrate.radius_ratio_min");
  cb.radius_ratio_max = r.num("calibrate.radius_ratio_max");
  cb.poisson_tolerance = r.num("calibrate.poisson_tolerance");
  cb.max_iterations = r.integer("calibrate.max_iterations");
  cb.elastic = r.flag("calibrate.elastic", true);
  cb.failure = r.flag("calibrate.failure");
  if (!cb.elastic && !cb.failure)
    r.error("calibrate.elastic", "calibrate.elastic",
            "contradictory settings: calibrate.elastic and calibrate.failure are both false, "
            "nothing to calibrate");
  cb.threshold_min = r.num("calibrate.threshold_min");
  cb.threshold_max = r.num("calibrate.threshold_max");
  cb.threshold_count = r.integer("calibrate.threshold_count");
  cb.output = r.output_path("calibrate.output");
  if (cb.radius_ratio_min >= cb.radius_ratio_max)
    r.error("calibrate.radius_ratio_max", "calibrate.radius_ratio_max",
            "contradictory settings: expected radius_ratio_max > radius_ratio_min");
  if (cb.threshold_min >= cb.threshold_max)
    r.error("calibrate.threshold_max", "calibrate.threshold_max",
            "contradictory settings: expected threshold_max > threshold_min");

  OutputSpec& o = c.output;
  o.curve_every = r.integer("output.curve_every");
  o.field_every = r.integer("output.field_every");
  o.curves = r.strings("output.curves");
  o.fields = r.flag("output.fields");
  if (const Value* v = r.get("output.curves"); v != nullptr && v->strings.empty())
    r.error("output.curves", "output.curves",
            "expected at least one column (e.g. [step, time]), found an empty list");
  if (const Value* v = r.get("output.curves")) {
    std::vector<std::string> names;
    for (const GroupSpec& g : c.groups)
      if (!in_list(names, g.name)) names.push_back(g.name);
    for (std::size_t i = 0; i < v->strings.size(); ++i) {
      const std::string& w = v->strings[i];
      const auto colon = w.find(':');
      if (colon == std::string::npos) continue;
      const std::string name = w.substr(colon + 1);
      if (!in_list(names, name))
        r.error_at(v->is_default ? r.where("output.curves") : v->item_srcs[i],
                   "output.curves[" + std::to_string(i) + "]",
                   "expected a declared boundary group name after '" + w.substr(0, colon + 1) +
                       "' (" + (names.empty() ? std::string("no groups declared") : join(names, ", ")) +
                       "), found '" + name + "'");
    }
  }
  return c;
}

// ---- resolved deck text ---------------------------------------------------------------------

std::string number_text(double v) {
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, ec == std::errc() ? p : buf);
  insert_point_before_exponent(s);
  return s;
}

std::string scalar_text(const std::string& s) {
  static const std::set<std::string> special{"true", "false", "yes", "no", "on", "off", "null",
                                             "y", "n", "none_"};
  bool plain = !s.empty() && (std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_');
  for (char ch : s)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_')) plain = false;
  std::string lower = s;
  for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (plain && !special.count(lower)) return s;
  std::string out = "\"";
  for (char ch : s) {
    switch (ch) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned char>(ch));
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

std::string value_text(const KeyInfo& k, const Value& v) {
  switch (k.kind) {
    case KeyKind::number: return v.word.empty() ? number_text(v.number) : v.word;
    case KeyKind::integer: return std::to_string(v.integer);
    case KeyKind::boolean: return v.boolean ? "true" : "false";
    case KeyKind::choice:
    case KeyKind::string: return scalar_text(v.word);
    case KeyKind::vec3:
      return "[" + number_text(v.vec.x()) + ", " + number_text(v.vec.y()) + ", " +
             number_text(v.vec.z()) + "]";
    case KeyKind::string_list: {
      std::vector<std::string> items;
      for (const auto& s : v.strings) items.push_back(scalar_text(s));
      return "[" + join(items, ", ") + "]";
    }
    default: return "";
  }
}

void emit_key(std::ostringstream& os, const Store& st, const KeyInfo& k,
              const std::string& resolved, const std::string& name, const std::string& first,
              const std::string& cont) {
  const Value* v = st.get(resolved);
  os << first << name << ":";
  if (v == nullptr) {
    os << " ~  # not set\n";
    return;
  }
  const char* comment = v->is_default ? "  # default" : "";
  if (k.kind == KeyKind::number_table || k.kind == KeyKind::integer_table) {
    if (v->rows.empty()) {
      os << " []" << comment << "\n";
      return;
    }
    os << comment << "\n";
    for (const auto& row : v->rows) {
      std::vector<std::string> cells;
      for (double x : row)
        cells.push_back(k.kind == KeyKind::integer_table
                            ? std::to_string(static_cast<long long>(x))
                            : number_text(x));
      os << cont << "  - [" << join(cells, ", ") << "]\n";
    }
    return;
  }
  os << " " << value_text(k, *v) << comment << "\n";
}

std::string resolved_text(const Store& st) {
  std::ostringstream os;
  os << "# granosim resolved deck: every declared key, numbers in SI units\n";
  std::vector<std::string> open;
  const auto& keys = deck_keys();
  auto indent = [](std::size_t depth) { return std::string(2 * depth, ' '); };
  for (const KeyInfo& k : keys) {
    if (k.path == "include" || k.path.find("[]") != std::string::npos) continue;
    std::vector<std::string> comps;
    std::string cur;
    for (char ch : k.path + ".") {
      if (ch == '.') {
        comps.push_back(cur);
        cur.clear();
      } else {
        cur += ch;
      }
    }
    std::size_t common = 0;
    while (common < open.size() && common + 1 < comps.size() && open[common] == comps[common])
      ++common;
    open.resize(common);
    while (open.size() + 1 < comps.size()) {
      const std::string section = comps[open.size()];
      os << indent(open.size()) << section << ":\n";
      open.push_back(section);
    }
    const std::string ind = indent(open.size());
    if (k.kind != KeyKind::map_list) {
      emit_key(os, st, k, k.path, comps.back(), ind, ind);
      continue;
    }
    const std::size_t n = st.list_sizes.count(k.path) ? st.list_sizes.at(k.path) : 0;
    if (n == 0) {
      os << ind << comps.back() << ": []" << (st.given(k.path) ? "" : "  # default") << "\n";
      continue;
    }
    os << ind << comps.back() << ":\n";
    const std::string prefix = k.path + "[].";
    for (std::size_t j = 0; j < n; ++j) {
      bool first = true;
      for (const KeyInfo& kk : keys) {
        if (kk.path.compare(0, prefix.size(), prefix) != 0) continue;
        const std::string leaf = kk.path.substr(prefix.size());
        emit_key(os, st, kk, k.path + "[" + std::to_string(j) + "]." + leaf, leaf,
                 first ? ind + "  - " : ind + "    ", ind + "    ");
        first = false;
      }
    }
  }
  return os.str();
}

}  // namespace

DeckError::DeckError(std::vector<std::string> msgs)
    : UserError(join(msgs, "\n")), messages(std::move(msgs)) {}

DeckResult load_deck(const std::string& path, const std::vector<std::string>& overrides,
                     DeckUse use) {
  Errors errors;
  Loader loader(errors);
  std::optional<Tree> root = loader.load(path, nullptr, "");
  if (!root || loader.fatal) throw DeckError(errors.list);
  for (const std::string& o : overrides) apply_override(*root, o, errors);

  Store st;
  st.sections[""] = root->src;
  walk(*root, "", "", st, errors);
  fill_defaults(st, errors);
  RunConfig config = map_config(st, errors, use);
  if (!errors.empty()) throw DeckError(errors.list);

  DeckResult result;
  result.warnings = errors.warnings;
  result.resolved_text = resolved_text(st);
  config.deck_text = result.resolved_text;
  result.config = std::move(config);
  result.source_path = path;
  return result;
}

}  // namespace granosim

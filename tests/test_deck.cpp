// Deck loading: units, defaults, includes, overrides, resolved text, schema, bad decks.
#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <typeinfo>

#include "core/sample/cell_grid.hpp"
#include "io/deck.hpp"
#include "io/schema.hpp"
#include "io/units.hpp"

using namespace granosim;
namespace fs = std::filesystem;

namespace {

const fs::path kDecks = fs::path(GRANOSIM_SOURCE_DIR) / "tests" / "decks";

// A fresh scratch directory per call (tests may run in parallel processes).
fs::path scratch_dir() {
  static std::atomic<int> counter{0};
  const fs::path dir = fs::temp_directory_path() /
                       ("granosim_deck_test_" + std::to_string(::getpid()) + "_" +
                        std::to_string(counter++));
  fs::create_directories(dir);
  return dir;
}

fs::path write_file(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

const char* kMinimal =
    "sample:\n"
    "  size: [4 um, 4 um, 4 um]\n"
    "  spacing: 1 um\n"
    "beam:\n"
    "  young_modulus: 100 GPa\n"
    "  radius_ratio: 0.5\n";

// The messages of the DeckError thrown by loading `path` (fails the test if none is thrown).
std::vector<std::string> deck_errors(const std::string& path,
                                     const std::vector<std::string>& overrides = {}) {
  try {
    load_deck(path, overrides);
  } catch (const DeckError& e) {
    return e.messages;
  }
  FAIL("no DeckError for " << path);
  return {};
}

// The SI value of a quantity that must parse.
double si(const char* text, Dimension dim) {
  const QuantityParse q = parse_quantity(text, dim);
  INFO(text << ": " << q.error);
  REQUIRE(q.ok);
  return q.value;
}

bool any_contains(const std::vector<std::string>& msgs, const std::string& part) {
  for (const auto& m : msgs)
    if (m.find(part) != std::string::npos) return true;
  return false;
}

std::string without_default_comments(std::string text) {
  const std::string mark = "  # default";
  for (auto pos = text.find(mark); pos != std::string::npos; pos = text.find(mark, pos))
    text.erase(pos, mark.size());
  return text;
}

void require_same(const RunConfig& a, const RunConfig& b) {
  CHECK(a.title == b.title);
  const SampleSpec &s = a.sample, &t = b.sample;
  CHECK(s.source == t.source);
  CHECK(s.shape.kind == t.shape.kind);
  CHECK(s.shape.size == t.shape.size);
  CHECK(s.shape.radius == t.shape.radius);
  CHECK(s.shape.length == t.shape.length);
  CHECK(s.seed == t.seed);
  CHECK(s.lattice == t.lattice);
  CHECK(s.spacing == t.spacing);
  CHECK(s.elements == t.elements);
  CHECK(s.mean_radius == t.mean_radius);
  CHECK(s.radius_dispersion == t.radius_dispersion);
  CHECK(s.volume_fraction == t.volume_fraction);
  CHECK(s.bonding == t.bonding);
  CHECK(s.bond_cutoff == t.bond_cutoff);
  CHECK(s.hull_edge_factor == t.hull_edge_factor);
  CHECK(s.file == t.file);
  CHECK(s.list_positions == t.list_positions);
  CHECK(s.list_radii == t.list_radii);
  CHECK(s.list_beams == t.list_beams);
  CHECK(a.material.density == b.material.density);
  CHECK(a.material.young_modulus == b.material.young_modulus);
  CHECK(a.material.poisson_ratio == b.material.poisson_ratio);
  CHECK(a.beam.young_modulus == b.beam.young_modulus);
  CHECK(a.beam.poisson_ratio == b.beam.poisson_ratio);
  CHECK(a.beam.radius_ratio == b.beam.radius_ratio);
  CHECK(a.failure.criterion == b.failure.criterion);
  CHECK(a.failure.hydrostatic_threshold == b.failure.hydrostatic_threshold);
  CHECK(a.failure.rankine_threshold == b.failure.rankine_threshold);
  CHECK(a.failure.volume == b.failure.volume);
  const IntegratorSpec &i = a.integrator, &j = b.integrator;
  CHECK(i.auto_time_step == j.auto_time_step);
  CHECK(i.time_step == j.time_step);
  CHECK(i.safety == j.safety);
  CHECK(i.damping == j.damping);
  CHECK(i.alpha == j.alpha);
  CHECK(i.beta == j.beta);
  CHECK(i.guard_interval == j.guard_interval);
  CHECK(i.max_speed == j.max_speed);
  REQUIRE(a.groups.size() == b.groups.size());
  for (std::size_t k = 0; k < a.groups.size(); ++k) {
    const GroupSpec &g = a.groups[k], &h = b.groups[k];
    CHECK(g.name == h.name);
    CHECK(g.region.kind == h.region.kind);
    CHECK(g.region.face_axis == h.region.face_axis);
    CHECK(g.region.face_side == h.region.face_side);
    CHECK(g.region.thickness == h.region.thickness);
    CHECK(g.region.min == h.region.min);
    CHECK(g.region.max == h.region.max);
    CHECK(g.region.axis_point == h.region.axis_point);
    CHECK(g.region.axis == h.region.axis);
    CHECK(g.region.radius == h.region.radius);
    CHECK(g.fix_translation == h.fix_translation);
    CHECK(g.fix_rotation == h.fix_rotation);
    CHECK(g.has_velocity == h.has_velocity);
    CHECK(g.velocity == h.velocity);
    CHECK(g.has_rotation == h.has_rotation);
    CHECK(g.rotation_axis == h.rotation_axis);
    CHECK(g.angular_rate == h.angular_rate);
    CHECK(g.force == h.force);
    CHECK(g.release_time == h.release_time);
  }
  CHECK(a.indenter.enabled == b.indenter.enabled);
  CHECK(a.indenter.radius == b.indenter.radius);
  CHECK(a.indenter.young_modulus == b.indenter.young_modulus);
  CHECK(a.indenter.poisson_ratio == b.indenter.poisson_ratio);
  CHECK(a.indenter.velocity == b.indenter.velocity);
  CHECK(a.indenter.gap == b.indenter.gap);
  CHECK(a.stop.max_steps == b.stop.max_steps);
  CHECK(a.stop.max_time == b.stop.max_time);
  CHECK(a.stop.max_travel == b.stop.max_travel);
  CHECK(a.stop.ruin_fraction == b.stop.ruin_fraction);
  CHECK(a.output.curve_every == b.output.curve_every);
  CHECK(a.output.field_every == b.output.field_every);
  CHECK(a.output.curves == b.output.curves);
  CHECK(a.output.fields == b.output.fields);
  const TestSpec &u = a.test, &v = b.test;
  CHECK(u.kind == v.kind);
  CHECK(u.grip_thickness == v.grip_thickness);
  CHECK(u.method == v.method);
  CHECK(u.increment == v.increment);
  CHECK(u.increments == v.increments);
  CHECK(u.strain_rate == v.strain_rate);
  CHECK(u.max_strain == v.max_strain);
  CHECK(u.tolerance == v.tolerance);
  CHECK(u.check_interval == v.check_interval);
  CHECK(u.max_relax_steps == v.max_relax_steps);
  CHECK(u.stop_drop == v.stop_drop);
  CHECK(u.middle_fraction == v.middle_fraction);
  const CalibrateSpec &k = a.calibrate, &l = b.calibrate;
  CHECK(k.young_modulus == l.young_modulus);
  CHECK(k.poisson_ratio == l.poisson_ratio);
  CHECK(k.strength == l.strength);
  CHECK(k.seeds == l.seeds);
  CHECK(k.radius_ratio_min == l.radius_ratio_min);
  CHECK(k.radius_ratio_max == l.radius_ratio_max);
  CHECK(k.poisson_tolerance == l.poisson_tolerance);
  CHECK(k.max_iterations == l.max_iterations);
  CHECK(k.elastic == l.elastic);
  CHECK(k.failure == l.failure);
  CHECK(k.threshold_min == l.threshold_min);
  CHECK(k.threshold_max == l.threshold_max);
  CHECK(k.threshold_count == l.threshold_count);
  CHECK(k.output == l.output);
}

}  // namespace

TEST_CASE("units convert deck quantities to SI", "[deck]") {
  CHECK(si("72.5 GPa", Dimension::pressure) == 72.5e9);
  CHECK(si("64 MPa", Dimension::pressure) == 64e6);
  CHECK(si("10 um", Dimension::length) == 1e-5);
  CHECK(si("10um", Dimension::length) == 1e-5);
  CHECK(si("10 \xC2\xB5m", Dimension::length) == 1e-5);  // micro sign
  CHECK(si("10 \xCE\xBCm", Dimension::length) == 1e-5);  // Greek mu
  CHECK(si("2 cm", Dimension::length) == 0.02);
  CHECK(si("0.3 m/s", Dimension::velocity) == 0.3);
  CHECK(si("1.5e-11 s", Dimension::time) == 1.5e-11);
  CHECK(si("15 ps", Dimension::time) == 15e-12);
  CHECK(si("200 mN", Dimension::force) == 0.2);
  CHECK(si("2200 kg/m^3", Dimension::density) == 2200.0);
  CHECK(si("2.2 g/cm^3", Dimension::density) == Approx(2200.0).epsilon(1e-15));
  CHECK(si("5 rad/s", Dimension::angular_velocity) == 5.0);
  CHECK(si("180 deg/s", Dimension::angular_velocity) == Approx(3.141592653589793));
  CHECK(si("3 mJ", Dimension::energy) == 3e-3);
  CHECK(si("2000 1/s", Dimension::rate) == 2000.0);  // test.strain_rate
  CHECK(si("1e4 /s", Dimension::rate) == 1e4);
  CHECK(si("1e4", Dimension::rate) == 1e4);
  CHECK(si("-4.5e3", Dimension::length) == -4500.0);  // a bare number is SI
  CHECK(si("0.25", Dimension::none) == 0.25);

  const QuantityParse furlong = parse_quantity("3 furlong", Dimension::length);
  CHECK_FALSE(furlong.ok);
  CHECK(furlong.error.find("unknown unit 'furlong'") != std::string::npos);
  const QuantityParse wrong = parse_quantity("10 GPa", Dimension::length);
  CHECK_FALSE(wrong.ok);
  CHECK(wrong.error == "expected a length (m), found '10 GPa' (a pressure (Pa))");
  CHECK_FALSE(parse_quantity("5 %", Dimension::none).ok);
  CHECK_FALSE(parse_quantity("GPa", Dimension::pressure).ok);
  CHECK_FALSE(parse_quantity("nan", Dimension::none).ok);
}

TEST_CASE("a minimal deck gets the documented defaults", "[deck]") {
  const fs::path dir = scratch_dir();
  const DeckResult r = load_deck(write_file(dir, "minimal.yaml", kMinimal).string());
  const RunConfig& c = r.config;
  RunConfig expected;  // the struct defaults of config.hpp must agree with the key table
  expected.sample.shape.size = Vec3(4e-6, 4e-6, 4e-6);
  expected.sample.spacing = 1e-6;
  expected.beam.young_modulus = 100e9;
  expected.beam.radius_ratio = 0.5;
  expected.output.curves = {"step", "time", "kinetic_energy", "elastic_energy", "broken_beams"};
  require_same(c, expected);
  CHECK(c.stop.max_time == kInfinity);
  CHECK(c.integrator.auto_time_step);
  CHECK(c.deck_text == r.resolved_text);
  CHECK(r.source_path == (dir / "minimal.yaml").string());
  CHECK(r.resolved_text.find("  density: 2200  # default\n") != std::string::npos);
  CHECK(r.resolved_text.find("  time_step: auto  # default\n") != std::string::npos);
  CHECK(r.resolved_text.find("  spacing: 1.0e-06\n") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("good deck: units, includes, groups map to RunConfig", "[deck]") {
  const DeckResult r = load_deck((kDecks / "good_basic.yaml").string());
  const RunConfig& c = r.config;
  CHECK(c.title == "basic deck: units, includes, groups");
  CHECK(c.sample.source == SampleSource::lattice);
  CHECK(c.sample.shape.kind == ShapeKind::box);
  CHECK(c.sample.shape.size == Vec3(20e-6, 10e-6, 5e-6));
  CHECK(c.sample.spacing == 1e-6);
  CHECK(c.sample.seed == 7);
  // includes: nested fragment < fragment < deck
  CHECK(c.material.density == Approx(2200.0).epsilon(1e-15));  // 2.2 g/cm^3, nested include
  CHECK(c.beam.poisson_ratio == 0.25);                         // nested include only
  CHECK(c.beam.young_modulus == 100e9);                        // fragment wins over nested
  CHECK(c.beam.radius_ratio == 0.5);                           // deck wins over fragment
  CHECK(c.failure.criterion == CriterionKind::hydrostatic);
  CHECK(c.failure.hydrostatic_threshold == 64e6);
  CHECK_FALSE(c.integrator.auto_time_step);
  CHECK(c.integrator.time_step == 1.5e-11);
  CHECK(c.integrator.damping == DampingKind::local);
  CHECK(c.integrator.alpha == 0.05);

  REQUIRE(c.groups.size() == 3);
  const GroupSpec& bottom = c.groups[0];
  CHECK(bottom.name == "bottom");
  CHECK(bottom.region.kind == RegionKind::face);
  CHECK(bottom.region.face_axis == 1);
  CHECK(bottom.region.face_side == -1);
  CHECK(bottom.region.thickness == 1e-6);
  CHECK(bottom.fix_translation == std::array<bool, 3>{false, true, false});
  CHECK_FALSE(bottom.has_velocity);
  CHECK_FALSE(bottom.has_rotation);
  CHECK(bottom.release_time == kInfinity);
  CHECK_FALSE(bottom.breakable);
  const GroupSpec& top = c.groups[1];
  CHECK(top.region.kind == RegionKind::box);
  CHECK(top.region.min == Vec3(0, 9e-6, 0));
  CHECK(top.region.max == Vec3(20e-6, 10e-6, 5e-6));
  CHECK(top.has_velocity);
  CHECK(top.velocity == Vec3(0, -0.3, 0));
  CHECK(top.fix_rotation == std::array<bool, 3>{true, true, true});
  CHECK(top.release_time == 2e-9);
  CHECK(top.breakable);  // the default
  const GroupSpec& spin = c.groups[2];
  CHECK(spin.region.kind == RegionKind::cylinder);
  CHECK(spin.region.axis == Vec3::UnitX());  // normalised
  CHECK(spin.region.radius == 2e-6);
  CHECK(spin.has_rotation);
  CHECK(spin.rotation_axis == Vec3::UnitZ());
  CHECK(spin.angular_rate == 5.0);
  CHECK(spin.force == Vec3(0, 0.2, 0));

  CHECK(c.indenter.enabled);
  CHECK(c.indenter.radius == 1e-5);
  CHECK(c.indenter.young_modulus == 1054e9);
  CHECK(c.stop.max_steps == 5000);
  CHECK(c.stop.max_travel == 5e-7);
  CHECK(c.stop.max_time == kInfinity);
  CHECK(c.output.curves ==
        std::vector<std::string>{"step", "time", "group_force:top", "group_displacement:bottom"});
  CHECK_FALSE(c.output.fields);
}

TEST_CASE("overrides given with --set win over the deck and its includes", "[deck]") {
  const std::string deck = (kDecks / "good_basic.yaml").string();
  const DeckResult r = load_deck(deck, {"beam.young_modulus=20 GPa", "sample.seed=42",
                                        "boundary[1].velocity=[0, -1 m/s, 0]",
                                        "integrator.time_step=auto", "stop.max_travel=",
                                        "integrator.damping=beta", "integrator.beta = 1.5",
                                        "title=run: two"});
  const RunConfig& c = r.config;
  CHECK(c.beam.young_modulus == 20e9);
  CHECK(c.beam.radius_ratio == 0.5);
  CHECK(c.sample.seed == 42);
  CHECK(c.groups[1].velocity == Vec3(0, -1, 0));
  CHECK(c.integrator.auto_time_step);
  CHECK(c.stop.max_travel == kInfinity);  // empty value: back to the default
  // and said so, once (an unset shell variable gives it as well)
  const std::string empty_warning =
      "--set stop.max_travel=: stop.max_travel: empty value: the key takes its default "
      "(granosim schema lists it), not the deck's value";
  CHECK(std::count(r.warnings.begin(), r.warnings.end(), empty_warning) == 1);
  CHECK(r.warnings.size() == 2);  // and integrator.alpha, which beta damping leaves unused
  CHECK(c.integrator.damping == DampingKind::beta);
  CHECK(c.integrator.beta == 1.5);
  CHECK(c.title == "run: two");

  const auto msgs = deck_errors(deck, {"beam.young_modulos=1", "sample.spacing=3 furlong",
                                       "boundary[7].velocity=[0, 0, 0]", "nonsense",
                                       "integrator.alpha=2", "sample..spacing=1"});
  CHECK(any_contains(msgs, "--set beam.young_modulos=1: beam.young_modulos: unknown key (did you "
                           "mean 'young_modulus'?)"));
  CHECK(any_contains(msgs, "--set sample.spacing=3 furlong: sample.spacing: expected a length "
                           "(m), found unknown unit 'furlong'"));
  CHECK(any_contains(msgs, "--set boundary[7].velocity=[0, 0, 0]: boundary[7]: expected an "
                           "existing list item, found a list of 3 items"));
  CHECK(any_contains(msgs, "--set nonsense: expected KEY=VALUE"));
  CHECK(any_contains(msgs, "--set integrator.alpha=2: integrator.alpha: expected a number in "
                           "[0, 1), found '2'"));
  CHECK(any_contains(msgs, "--set sample..spacing=1: expected KEY.PATH=VALUE"));  // empty segment
  CHECK(msgs.size() == 6);
}

TEST_CASE("later includes win over earlier ones, --set can add sections", "[deck]") {
  const fs::path dir = scratch_dir();
  fs::create_directories(dir / "frag");
  write_file(dir / "frag", "a.yaml", "beam: {young_modulus: 1 GPa, radius_ratio: 0.1}\n");
  write_file(dir / "frag", "b.yaml", "beam: {young_modulus: 2 GPa}\n");
  const fs::path deck = write_file(
      dir, "deck.yaml",
      "include: [frag/a.yaml, frag/b.yaml]\nsample: {size: [1, 1, 1], spacing: 0.1}\n");
  const DeckResult r = load_deck(deck.string(), {"indenter.enabled=yes"});
  CHECK(r.config.beam.young_modulus == 2e9);
  CHECK(r.config.beam.radius_ratio == 0.1);
  CHECK(r.config.indenter.enabled);
  fs::remove_all(dir);
}

TEST_CASE("resolved text reloads to the same configuration", "[deck]") {
  const fs::path dir = scratch_dir();
  std::vector<std::string> decks = {(kDecks / "good_basic.yaml").string(),
                                    write_file(dir, "minimal.yaml", kMinimal).string()};
  // explicit list source, cylinder and a sample file path
  write_file(dir, "sample.h5", "not really HDF5; only existence is checked here\n");
  decks.push_back(write_file(dir, "list.yaml",
                             "title: 'quotes \" and \\\\ backslash'\n"
                             "sample:\n  source: list\n  size: [4 um, 3 um, 2 um]\n  list:\n"
                             "    elements: [[0, 0, 0, 1 um], [2 um, 0, 0, 1.1 um], "
                             "[1e-6, 1.7e-6, 0, 0.3333333333333333e-6]]\n"
                             "    beams: [[0, 1], [1, 2]]\n"
                             "beam: {young_modulus: 0.1 TPa, radius_ratio: 0.7}\n"
                             "stop: {max_time: 1.0e-7, max_travel: .inf}\n")
                      .string());
  decks.push_back(write_file(dir, "file.yaml",
                             "sample: {source: file, file: sample.h5, shape: cylinder, "
                             "radius: 3 um, length: 9 um}\n"
                             "beam: {young_modulus: 1 GPa, radius_ratio: 2}\n"
                             "failure: {criterion: rankine, rankine_threshold: 0.1 GPa}\n")
                      .string());
  for (std::size_t i = 0; i < decks.size(); ++i) {
    INFO(decks[i]);
    const DeckResult first = load_deck(decks[i]);
    const fs::path again = write_file(dir, "resolved_" + std::to_string(i) + ".yaml",
                                      first.resolved_text);
    const DeckResult second = load_deck(again.string());
    require_same(first.config, second.config);
    CHECK(without_default_comments(second.resolved_text) ==
          without_default_comments(first.resolved_text));
  }
  const DeckResult list = load_deck(decks[2]);
  CHECK(list.config.title == "quotes \" and \\\\ backslash");  // single quotes: no escapes
  CHECK(list.config.sample.list_radii[2] == 0.3333333333333333e-6);
  CHECK(list.config.sample.list_beams[1] == std::array<Index, 2>{1, 2});
  const DeckResult file = load_deck(decks[3]);
  CHECK(fs::path(file.config.sample.file).is_absolute());
  CHECK(fs::equivalent(file.config.sample.file, dir / "sample.h5"));
  fs::remove_all(dir);
}

// Paths in a deck file are relative to that file's directory (an include's to the include's),
// paths given with --set to the working directory, as a shell user expects.
TEST_CASE("file paths are relative to the deck file naming them or to the working directory",
          "[deck]") {
  const fs::path dir = scratch_dir();
  fs::create_directories(dir / "decks" / "frag");
  fs::create_directories(dir / "work" / "data");
  for (const fs::path& p : {dir / "decks" / "frag" / "s.h5", dir / "work" / "data" / "s.h5"})
    std::ofstream(p) << "only existence is checked here\n";
  write_file(dir / "decks" / "frag", "file.yaml",
             "sample: {source: file, file: s.h5, size: [4 um, 4 um, 4 um]}\n"
             "calibrate: {output: out/material.yaml}\n");
  const fs::path deck = write_file(dir / "decks", "deck.yaml",
                                   "include: [frag/file.yaml]\n"
                                   "beam: {young_modulus: 100 GPa, radius_ratio: 0.5}\n");
  const fs::path saved = fs::current_path();
  fs::current_path(dir / "work");
  const DeckResult in_file = load_deck(deck.string());
  const DeckResult by_set =
      load_deck(deck.string(), {"sample.file=data/s.h5", "calibrate.output=cal/material.yaml"});
  fs::current_path(saved);
  CHECK(in_file.config.sample.file == (dir / "decks" / "frag" / "s.h5").lexically_normal());
  CHECK(in_file.config.calibrate.output ==
        (dir / "decks" / "frag" / "out" / "material.yaml").lexically_normal());
  CHECK(by_set.config.sample.file == (dir / "work" / "data" / "s.h5").lexically_normal());
  CHECK(by_set.config.calibrate.output ==
        (dir / "work" / "cal" / "material.yaml").lexically_normal());
  fs::remove_all(dir);
}

// `none` unsets a number key that has no default, e.g. one that an include sets and that
// contradicts the deck's choice; a key with a default or a required one does not take it.
TEST_CASE("the word none unsets a number key without a default", "[deck]") {
  const fs::path dir = scratch_dir();
  write_file(dir, "radius.yaml", "sample: {mean_radius: 0.2 um}\n");
  const fs::path deck =
      write_file(dir, "deck.yaml",
                 "include: [radius.yaml]\n"
                 "sample: {source: random, size: [4 um, 4 um, 4 um], elements: 500}\n"
                 "beam: {young_modulus: 100 GPa, radius_ratio: 0.5}\n");
  CHECK(any_contains(deck_errors(deck.string()), "contradictory settings"));
  const DeckResult r = load_deck(deck.string(), {"sample.mean_radius=none"});
  CHECK(r.config.sample.elements == 500);
  CHECK(r.config.sample.mean_radius == 0.0);
  const fs::path plain = write_file(dir, "plain.yaml",
                                    "sample: {source: random, size: [4 um, 4 um, 4 um], "
                                    "elements: 500, mean_radius: none}\n"
                                    "beam: {young_modulus: 100 GPa, radius_ratio: 0.5}\n");
  CHECK(load_deck(plain.string()).config.sample.mean_radius == 0.0);
  CHECK(any_contains(deck_errors(plain.string(), {"sample.radius_dispersion=none"}),
                     "sample.radius_dispersion: expected a number"));
  CHECK(any_contains(deck_errors(plain.string(), {"beam.radius_ratio=none"}),
                     "beam.radius_ratio: expected a number"));
  fs::remove_all(dir);
}

TEST_CASE("schema text lists every declared key with its default", "[deck]") {
  const std::string text = schema_text();
  REQUIRE(deck_keys().size() > 60);
  for (const KeyInfo& k : deck_keys()) {
    INFO(k.path);
    CHECK(text.find("\n" + k.path + "\n") != std::string::npos);
    CHECK_FALSE(k.doc.empty());
  }
  CHECK(text.find("material.density\n    type: number, density, unit kg/m^3\n"
                  "    default: 2200\n    allowed: a density (kg/m^3) in (0, inf)\n") !=
        std::string::npos);
  CHECK(text.find("boundary[].velocity") != std::string::npos);
  CHECK(find_key("boundary[].face") != nullptr);
  CHECK(find_key("boundary.face") == nullptr);
  CHECK(is_section("sample.list"));
}

TEST_CASE("settings without effect are warned about, at their place", "[deck]") {
  const fs::path dir = scratch_dir();
  const std::string deck = std::string(kMinimal) +
                           "failure:\n"
                           "  hydrostatic_threshold: 64 MPa\n"
                           "integrator:\n"
                           "  damping: none\n"
                           "  alpha: 0.5\n"
                           "stop:\n"
                           "  max_travel: 1 um\n";
  const fs::path p = write_file(dir, "unused.yaml", deck);
  const DeckResult r = load_deck(p.string());
  INFO([&] {
    std::string all;
    for (const auto& w : r.warnings) all += w + "\n";
    return all;
  }());
  REQUIRE(r.warnings.size() == 3);
  CHECK(any_contains(r.warnings,
                     "unused.yaml:8:26: failure.hydrostatic_threshold: has no effect: "
                     "failure.criterion is none (its default)"));
  CHECK(any_contains(r.warnings, "unused.yaml:11:10: integrator.alpha: has no effect"));
  CHECK(any_contains(r.warnings, "unused.yaml:13:15: stop.max_travel: has no effect"));
  // A lattice cutoff at exactly a neighbour shell (here the nearest, 1 x the spacing).
  const DeckResult shell =
      load_deck(p.string(), {"sample.bond_cutoff=1", "failure.criterion=none",
                             "integrator.damping=local", "indenter.enabled=true"});
  CHECK(any_contains(shell.warnings,
                     "sample.bond_cutoff: a cutoff of exactly a neighbour "
                     "distance of the lattice (1 x the spacing)"));
  // Given where they act, or a criterion chosen (none included): no warning.
  const DeckResult ok = load_deck(
      p.string(), {"failure.criterion=none", "integrator.damping=local", "indenter.enabled=true"});
  CHECK(ok.warnings.empty());
}

TEST_CASE("quoted text with escaped quotes is closed, an unclosed one is an error", "[deck]") {
  const fs::path dir = scratch_dir();
  // Escaped quotes inside (\" and '') do not close the text; a quote in a comment after it
  // is not read as the closing one.
  const fs::path good = write_file(dir, "quoted.yaml",
                                   std::string(kMinimal) +
                                       "title: \"a \\\"b\\\" 'c'\"  # \"\n"
                                       "output:\n"
                                       "  curves: ['step', 'time''s']\n");
  const DeckResult r = load_deck(good.string(), {"output.curves=[step]"});
  CHECK(r.config.title == "a \"b\" 'c'");
  // The same title never closed: the keys after it would be read into it.
  const fs::path bad = write_file(dir, "unclosed.yaml", "title: 'it''s\n" + std::string(kMinimal));
  const auto msgs = deck_errors(bad.string());
  CHECK(any_contains(msgs,
                     "unclosed.yaml:1:8: title: expected a closing ' for the quoted text "
                     "that starts here, found the end of the file"));
}

// A UTF-8 byte-order mark before the deck (some editors write one): yaml-cpp skips it, and
// positions count from after it, as an editor shows them; the quote check must not read the
// text 3 bytes off (it refused a valid double-quoted item as an unclosed ' and let an
// unclosed title swallow the deck).
TEST_CASE("a deck that starts with a byte-order mark reads as without it", "[deck]") {
  const fs::path dir = scratch_dir();
  const std::string bom = "\xEF\xBB\xBF";
  const std::string body = std::string(kMinimal) + "output: {curves: ['step', \"time\"]}\n";
  const DeckResult with = load_deck(write_file(dir, "bom.yaml", bom + body).string());
  const DeckResult without = load_deck(write_file(dir, "plain.yaml", body).string());
  CHECK(with.config.output.curves == std::vector<std::string>{"step", "time"});
  CHECK(with.resolved_text == without.resolved_text);
  const auto msgs =
      deck_errors(write_file(dir, "bom_unclosed.yaml", bom + "title: \"abc\n" + kMinimal).string());
  CHECK(any_contains(msgs,
                     "bom_unclosed.yaml:1:8: title: expected a closing \" for the quoted text "
                     "that starts here, found the end of the file"));
  const auto unknown =
      deck_errors(write_file(dir, "bom_key.yaml", bom + "bogus: 1\n" + kMinimal).string());
  CHECK(any_contains(unknown, "bom_key.yaml:1:1: bogus: unknown key"));
}

TEST_CASE("a missing deck file is a user error", "[deck]") {
  const auto msgs = deck_errors("no/such/deck.yaml");
  REQUIRE(msgs.size() == 1);
  CHECK(msgs[0] == "no/such/deck.yaml: cannot open deck");
  CHECK_THROWS_AS(load_deck("no/such/deck.yaml"), UserError);
}

TEST_CASE("bad decks report every expected message", "[deck]") {
  const fs::path dir = kDecks / "bad";
  int decks = 0;
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& deck : files) {
    fs::path expected_file = deck;
    expected_file.replace_extension(".expected");
    if (!fs::exists(expected_file)) continue;  // an include fragment of another bad deck
    ++decks;
    SECTION(deck.filename().string()) {
      std::vector<std::string> msgs;
      try {
        load_deck(deck.string());
        FAIL("no error for " << deck);
      } catch (const DeckError& e) {
        msgs = e.messages;
        CHECK(std::string(e.what()).find(msgs.front()) != std::string::npos);
      }
      std::ifstream in(expected_file);
      std::string line;
      int lines = 0;
      while (std::getline(in, line)) {
        if (line.empty()) continue;
        ++lines;
        INFO("messages:\n" << [&] {
          std::string all;
          for (const auto& m : msgs) all += m + "\n";
          return all;
        }());
        CHECK(any_contains(msgs, line));
      }
      CHECK(lines > 0);
    }
  }
  CHECK(decks >= 14);
}

// ---- mutation audit of the input side: behaviours no other test pins down -----------------

namespace {

// The messages of loading kMinimal with `overrides` (fails the test if it loads).
std::vector<std::string> minimal_errors(const std::vector<std::string>& overrides) {
  const fs::path dir = scratch_dir();
  const auto msgs = deck_errors(write_file(dir, "minimal.yaml", kMinimal).string(), overrides);
  fs::remove_all(dir);
  return msgs;
}

DeckResult load_minimal(const std::vector<std::string>& overrides) {
  const fs::path dir = scratch_dir();
  DeckResult r = load_deck(write_file(dir, "minimal.yaml", kMinimal).string(), overrides);
  fs::remove_all(dir);
  return r;
}

std::string all_lines(const std::vector<std::string>& msgs) {
  std::string all;
  for (const auto& m : msgs) all += m + "\n";
  return all;
}

}  // namespace

TEST_CASE("units: prefixes and spellings the shipped decks do not use convert exactly", "[deck]") {
  CHECK(si("2 km", Dimension::length) == 2000.0);
  CHECK(si("3 kN", Dimension::force) == 3000.0);
  CHECK(si("0.1 TPa", Dimension::pressure) == 1e11);
  CHECK(si("500 mrad/s", Dimension::angular_velocity) == 0.5);
  CHECK(si("1e3 s^-1", Dimension::rate) == 1000.0);
  CHECK(si("2200 kg/m3", Dimension::density) == 2200.0);
  CHECK(si("-.inf", Dimension::length) == -kInfinity);
  CHECK(si(".inf", Dimension::time) == kInfinity);
  CHECK(si("inf", Dimension::time) == kInfinity);
  CHECK(parse_plain_number(" 12 ") == std::optional<double>(12.0));
  CHECK_FALSE(parse_plain_number("12abc").has_value());
  CHECK_FALSE(parse_plain_number("12 m").has_value());
  CHECK(dimension_description(Dimension::angular_velocity) == "an angular velocity (rad/s)");
  CHECK(dimension_description(Dimension::energy) == "an energy (J)");
  CHECK(dimension_description(Dimension::length) == "a length (m)");
}

TEST_CASE("key table ranges hold at their ends", "[deck]") {
  const auto msgs = minimal_errors({"sample.radius_dispersion=0.95", "test.stop_drop=1",
                                    "calibrate.seeds=101", "calibrate.threshold_count=1",
                                    "material.poisson_ratio=0.5", "test.increment=0.2"});
  INFO(all_lines(msgs));
  CHECK(any_contains(msgs,
                     "--set sample.radius_dispersion=0.95: sample.radius_dispersion: "
                     "expected a number in [0, 0.9], found '0.95'"));
  CHECK(any_contains(msgs,
                     "--set test.stop_drop=1: test.stop_drop: expected a number in (0, 1), "
                     "found '1'"));
  CHECK(any_contains(msgs,
                     "--set calibrate.seeds=101: calibrate.seeds: expected an integer in "
                     "[1, 100], found '101'"));
  CHECK(any_contains(msgs,
                     "--set calibrate.threshold_count=1: calibrate.threshold_count: "
                     "expected an integer in [2, 20], found '1'"));
  CHECK(any_contains(msgs,
                     "--set material.poisson_ratio=0.5: material.poisson_ratio: expected "
                     "a number in [0, 0.5), found '0.5'"));
  CHECK(any_contains(msgs,
                     "--set test.increment=0.2: test.increment: expected a number in "
                     "(0, 0.1], found '0.2'"));
  CHECK(msgs.size() == 6);

  // The closed ends and the infinite ends that the table admits.
  const DeckResult r =
      load_minimal({"sample.radius_dispersion=0.9", "sample.seed=0", "stop.max_time=.inf",
                    "boundary=[{name: g, region: all, release_time: 0}]", "calibrate.seeds=100",
                    "calibrate.threshold_count=20", "test.increment=0.1"});
  CHECK(r.config.sample.radius_dispersion == 0.9);
  CHECK(r.config.sample.seed == 0);
  CHECK(r.config.stop.max_time == kInfinity);
  REQUIRE(r.config.groups.size() == 1);
  CHECK(r.config.groups[0].release_time == 0.0);
  CHECK(r.config.calibrate.seeds == 100);
  CHECK(r.config.calibrate.threshold_count == 20);
  CHECK(load_minimal({"stop.max_time=inf"}).config.stop.max_time == kInfinity);
  CHECK(any_contains(minimal_errors({"boundary=[{name: g, region: all, release_time: -.inf}]"}),
                     "boundary[0].release_time: expected a time (s) in [0, inf], found '-.inf'"));
}

TEST_CASE("failure.contact_loads defaults to true, booleans take on and off", "[deck]") {
  CHECK(load_minimal({}).config.failure.contact_loads);
  for (const char* off : {"off", "Off", "OFF", "no", "false"}) {
    INFO(off);
    CHECK_FALSE(
        load_minimal({std::string("failure.contact_loads=") + off}).config.failure.contact_loads);
  }
  CHECK(load_minimal({"indenter.enabled=on"}).config.indenter.enabled);
  CHECK(any_contains(minimal_errors({"failure.contact_loads=0"}),
                     "--set failure.contact_loads=0: failure.contact_loads: expected true or "
                     "false, found '0'"));
}

TEST_CASE("expected texts name a key's special words, list words and table range", "[deck]") {
  const auto msgs = minimal_errors(
      {"integrator.time_step=-1 s", "boundary=[{name: g, region: all, fix: {x: 1}}]",
       "sample.list.beams=5", "sample.size=[1 um]", "sample.shape=" + std::string(70, 'q')});
  INFO(all_lines(msgs));
  CHECK(any_contains(msgs,
                     "--set integrator.time_step=-1 s: integrator.time_step: expected a "
                     "time (s) in (0, inf) or auto, found '-1 s'"));
  CHECK(any_contains(msgs, ": boundary[0].fix: expected a list of: x, y, z, all, found a map"));
  CHECK(any_contains(msgs,
                     "--set sample.list.beams=5: sample.list.beams: expected a list of "
                     "rows [i, j] of integers in [0, inf), found '5'"));
  // One item, and long text cut to 57 characters.
  CHECK(any_contains(msgs,
                     "--set sample.size=[1 um]: sample.size: expected a list of 3 lengths "
                     "(m) in (0, inf), found a list of 1 item"));
  CHECK_FALSE(any_contains(msgs, "found a list of 1 items"));
  CHECK(any_contains(msgs, "sample.shape: expected one of: box, cylinder, found '" +
                               std::string(57, 'q') + "...'"));
  CHECK(msgs.size() == 5);
}

TEST_CASE("values nested 64 levels deep are read, deeper ones refused", "[deck]") {
  const fs::path dir = scratch_dir();
  // The root map is level 0, title's value level 1: n brackets put the scalar at level n + 1.
  auto nested = [&](int n) {
    return write_file(
        dir, "nested_" + std::to_string(n) + ".yaml",
        std::string(kMinimal) + "title: " + std::string(n, '[') + "x" + std::string(n, ']') + "\n");
  };
  const auto ok = deck_errors(nested(63).string());
  INFO(all_lines(ok));
  CHECK(ok.size() == 1);
  CHECK(any_contains(ok, "nested_63.yaml:7:8: title: expected a string, found a list of 1 item"));
  const auto deep = deck_errors(nested(64).string());
  CHECK(any_contains(deep, "expected values nested at most 64 levels deep"));
  fs::remove_all(dir);
}

TEST_CASE("a trailing document marker after the deck is harmless", "[deck]") {
  const fs::path dir = scratch_dir();
  const DeckResult r =
      load_deck(write_file(dir, "trailing.yaml", std::string(kMinimal) + "---\n").string());
  CHECK(r.config.beam.young_modulus == 100e9);
  fs::remove_all(dir);
}

TEST_CASE("include: a single path, bad entries, a fragment that is no map, a directory", "[deck]") {
  const fs::path dir = scratch_dir();
  fs::create_directories(dir / "sub");
  write_file(dir, "beam.yaml", "beam: {young_modulus: 7 GPa, radius_ratio: 0.3}\n");
  write_file(dir, "list.yaml", "- 1\n- 2\n");
  const char* sample = "sample: {size: [4 um, 4 um, 4 um], spacing: 1 um}\n";
  const DeckResult one =
      load_deck(write_file(dir, "one.yaml", std::string("include: beam.yaml\n") + sample).string());
  CHECK(one.config.beam.young_modulus == 7e9);
  CHECK(one.config.beam.radius_ratio == 0.3);

  const auto nested = deck_errors(
      write_file(dir, "nested.yaml", std::string("include: [beam.yaml, [x.yaml]]\n") + sample)
          .string());
  INFO(all_lines(nested));
  CHECK(any_contains(nested,
                     "nested.yaml:1:22: include[1]: expected a file path, found a list "
                     "of 1 item"));
  CHECK(nested.size() == 1);

  const auto map = deck_errors(
      write_file(dir, "map.yaml", std::string("include: {a: beam.yaml}\n") + sample).string());
  CHECK(any_contains(map, "map.yaml:1:10: include: expected a list of file paths, found a map"));

  // A fragment that is no map is reported, and the deck's own errors are still read.
  const auto frag = deck_errors(
      write_file(dir, "frag.yaml",
                 std::string("include: [list.yaml, beam.yaml]\n") + sample + "colour: red\n")
          .string());
  INFO(all_lines(frag));
  CHECK(any_contains(frag,
                     "list.yaml:1:1: expected a map of deck keys at the top level, found "
                     "a list of 2 items"));
  CHECK(any_contains(frag, "frag.yaml:3:1: colour: unknown key"));

  const auto sub =
      deck_errors(write_file(dir, "sub.yaml", std::string("include: [sub]\n") + sample).string());
  CHECK(any_contains(sub, "sub.yaml:1:11: include[0]: expected an existing YAML file, found '" +
                              (dir / "sub").string() + "' (cannot open it)"));
  const auto deck_dir = deck_errors((dir / "sub").string());
  REQUIRE(deck_dir.size() == 1);
  CHECK(deck_dir[0] == (dir / "sub").string() + ": cannot open deck");
  fs::remove_all(dir);
}

TEST_CASE("set overrides: no include, no empty segment before an index, no key inside a value",
          "[deck]") {
  const auto msgs = minimal_errors({"include=a.yaml", "boundary.[0].velocity=[0, 0, 0]",
                                    "sample.size.x=1", "boundary[0]name=b"});
  INFO(all_lines(msgs));
  // A name after an index needs its '.' ("boundary[0]name" is not boundary[0].name).
  CHECK(any_contains(msgs,
                     "--set boundary[0]name=b: expected KEY.PATH=VALUE with KEY.PATH like "
                     "sample.size or boundary[0].velocity, found 'boundary[0]name'"));
  CHECK(any_contains(msgs, "--set include=a.yaml: include: include is only allowed in deck files"));
  CHECK(any_contains(msgs,
                     "--set boundary.[0].velocity=[0, 0, 0]: expected KEY.PATH=VALUE with "
                     "KEY.PATH like sample.size or boundary[0].velocity, found "
                     "'boundary.[0].velocity'"));
  CHECK(any_contains(msgs,
                     "--set sample.size.x=1: sample.size: expected a map to set 'x' in, "
                     "found a list of 3 items"));
  CHECK(msgs.size() == 4);
}

TEST_CASE("a section or list item of the wrong type is one error, not missing keys too", "[deck]") {
  const fs::path dir = scratch_dir();
  const auto beam = deck_errors(
      write_file(dir, "beam.yaml", "sample: {size: [4 um, 4 um, 4 um], spacing: 1 um}\nbeam: 5\n")
          .string());
  INFO(all_lines(beam));
  REQUIRE(beam.size() == 1);
  CHECK(beam[0] == (dir / "beam.yaml").string() +
                       ":2:7: beam: expected a map of keys (young_modulus, poisson_ratio, "
                       "radius_ratio), found '5'");
  const auto item =
      deck_errors(write_file(dir, "item.yaml", std::string(kMinimal) + "boundary: [5]\n").string());
  INFO(all_lines(item));
  REQUIRE(item.size() == 1);
  CHECK(item[0].find((dir / "item.yaml").string() +
                     ":7:12: boundary[0]: expected a map of keys (name, region, face, ") == 0);
  CHECK(item[0].find("), found '5'") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("integers: scientific notation up to 9e15, no trailing text", "[deck]") {
  CHECK(load_minimal({"stop.max_steps=1e6"}).config.stop.max_steps == 1000000);
  const auto msgs = minimal_errors({"stop.max_steps=1e16", "output.curve_every=12abc"});
  INFO(all_lines(msgs));
  CHECK(any_contains(msgs,
                     "--set stop.max_steps=1e16: stop.max_steps: expected an integer in "
                     "[1, inf), found '1e16' (in scientific notation at most 9e15"));
  CHECK(any_contains(msgs,
                     "--set output.curve_every=12abc: output.curve_every: expected an "
                     "integer in [1, inf), found '12abc'"));
  CHECK(msgs.size() == 2);
  // Digits beyond the 64-bit range: no hint to write the digits.
  for (const char* big : {"9223372036854775808", "-9223372036854775809"}) {
    const auto over = minimal_errors({std::string("stop.max_steps=") + big});
    REQUIRE(over.size() == 1);
    CHECK(over[0] == std::string("--set stop.max_steps=") + big +
                         ": stop.max_steps: expected an integer in [1, inf), found '" + big +
                         "' (beyond the whole numbers a deck can hold, -9223372036854775808 to "
                         "9223372036854775807)");
  }
  CHECK(load_minimal({"stop.max_steps=9223372036854775807"}).config.stop.max_steps ==
        9223372036854775807);
}

TEST_CASE("output.curves: a NAME pattern needs a name, an empty list is refused", "[deck]") {
  const auto named = minimal_errors({"output.curves=[step, \"group_force:\"]"});
  INFO(all_lines(named));
  REQUIRE(named.size() == 1);
  CHECK(any_contains(named, "output.curves[1]: expected one of: step, time, "));
  CHECK(any_contains(named, ", found 'group_force:'"));
  const auto empty = minimal_errors({"output.curves=[]"});
  REQUIRE(empty.size() == 1);
  CHECK(empty[0] ==
        "--set output.curves=[]: output.curves: expected at least one column (e.g. "
        "[step, time]), found an empty list");
}

TEST_CASE("a table with many bad rows reports the first 20", "[deck]") {
  std::string rows = "sample.list.elements=[";
  for (int i = 0; i < 25; ++i) rows += std::string(i ? ", " : "") + "[0, 0, 0, x]";
  rows += "]";
  const auto msgs = minimal_errors({rows});
  CHECK(msgs.size() == 20);
  CHECK(any_contains(msgs, "sample.list.elements[19][3]: expected a length (m), found 'x'"));
  CHECK_FALSE(any_contains(msgs, "sample.list.elements[20]"));
}

TEST_CASE("mechanical test settings: cylinder, grips, required keys", "[deck]") {
  const auto box = minimal_errors({"test.type=tensile", "test.grip_thickness=1 um"});
  INFO(all_lines(box));
  REQUIRE(box.size() == 1);
  CHECK(box[0] ==
        "--set test.type=tensile: sample.shape: contradictory settings: test.type tensile "
        "needs a cylinder along x, found shape box");
  const std::vector<std::string> cylinder = {"sample.shape=cylinder", "sample.radius=2 um",
                                             "sample.length=4 um", "test.type=torsion"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), cylinder.begin(), cylinder.end());
    return extra;
  };
  const auto meet = minimal_errors(with({"test.grip_thickness=2 um"}));
  INFO(all_lines(meet));
  REQUIRE(meet.size() == 1);
  CHECK(meet[0] ==
        "--set test.grip_thickness=2 um: test.grip_thickness: contradictory settings: "
        "expected two grips thinner than half of sample.length (4e-06 m), found "
        "2e-06 m each: no sample is left between them");
  const auto no_grip = minimal_errors(with({}));
  INFO(all_lines(no_grip));
  CHECK(any_contains(no_grip,
                     "--set test.type=torsion: test.grip_thickness: expected a length "
                     "(m) in (0, inf) (required when test.type is torsion), found "
                     "nothing"));
  const auto no_rate = minimal_errors({"test.method=loading"});
  INFO(all_lines(no_rate));
  REQUIRE(no_rate.size() == 1);
  CHECK(no_rate[0] ==
        "--set test.method=loading: test.strain_rate: expected a rate (1/s) in "
        "(0, inf) (required when test.method is loading), found nothing");
}

// io/deck.cpp map_sample: beside sample.file, the keys that would make a sample are named as
// doing nothing (the minimal deck's size and spacing, and the two set here), the others not.
TEST_CASE("a sample file's deck names its generation keys as having no effect", "[deck]") {
  const std::string file = (kDecks / "good_basic.yaml").string();  // any existing file
  const DeckResult r = load_minimal(
      {"sample.source=file", "sample.file=" + file, "sample.elements=3000", "sample.seed=7"});
  const std::string why =
      "has no effect: the sample (shape, elements, beams) comes from sample.file";
  for (const char* key : {"sample.size", "sample.spacing", "sample.elements", "sample.seed"})
    CHECK_THAT(all_lines(r.warnings), Catch::Contains(std::string(key) + ": " + why));
  CHECK(r.warnings.size() == 4);
  CHECK(load_minimal({}).warnings.empty());  // generated: the same keys are the sample's
}

TEST_CASE("calibrate with neither step is refused", "[deck]") {
  const auto msgs = minimal_errors({"calibrate.elastic=false"});
  REQUIRE(msgs.size() == 1);
  CHECK(msgs[0] ==
        "--set calibrate.elastic=false: calibrate.elastic: contradictory settings: "
        "calibrate.elastic and calibrate.failure are both false, nothing to "
        "calibrate");
  CHECK_FALSE(
      load_minimal({"calibrate.elastic=false", "calibrate.failure=true"}).config.calibrate.elastic);
}

TEST_CASE("group names take letters, digits, '_' and '-' only", "[deck]") {
  const DeckResult ok = load_minimal({"boundary=[{name: top-1_x, region: all}]"});
  REQUIRE(ok.config.groups.size() == 1);
  CHECK(ok.config.groups[0].name == "top-1_x");
  const auto msgs = minimal_errors({"boundary=[{name: a b, region: all}]"});
  REQUIRE(msgs.size() == 1);
  CHECK(msgs[0] ==
        "--set boundary=[{name: a b, region: all}]: boundary[0].name: expected a name "
        "of letters, digits, '_' and '-' (it names CSV columns), found 'a b'");
}

TEST_CASE("unused damping, stop and failure settings are warned about", "[deck]") {
  const DeckResult r = load_minimal(
      {"integrator.beta=2", "stop.ruin_fraction=0.5", "failure.rankine_threshold=1 MPa"});
  INFO(all_lines(r.warnings));
  CHECK(r.warnings.size() == 3);
  CHECK(any_contains(r.warnings,
                     "--set integrator.beta=2: integrator.beta: has no effect: it is "
                     "the beta damping's factor, and integrator.damping is none"));
  CHECK(any_contains(r.warnings,
                     "--set stop.ruin_fraction=0.5: stop.ruin_fraction: has no "
                     "effect: it stops on the indenter's travel or load"));
  CHECK(any_contains(r.warnings,
                     "--set failure.rankine_threshold=1 MPa: "
                     "failure.rankine_threshold: has no effect: failure.criterion "
                     "is none (its default)"));
  // An hcp lattice's third shell, sqrt(8/3) x the spacing.
  const DeckResult hcp =
      load_minimal({"sample.lattice=hcp", "sample.bond_cutoff=1.632993161855452"});
  INFO(all_lines(hcp.warnings));
  CHECK(any_contains(hcp.warnings,
                     "sample.bond_cutoff: a cutoff of exactly a neighbour distance "
                     "of the lattice (1.632993161855452 x the spacing)"));
}

TEST_CASE("resolved text quotes a title that YAML would read as null", "[deck]") {
  const fs::path dir = scratch_dir();
  const DeckResult r =
      load_deck(write_file(dir, "null.yaml", std::string(kMinimal) + "title: \"null\"\n").string());
  CHECK(r.config.title == "null");
  CHECK(r.resolved_text.find("title: \"null\"\n") != std::string::npos);
  const DeckResult again = load_deck(write_file(dir, "again.yaml", r.resolved_text).string());
  CHECK(again.config.title == "null");
  fs::remove_all(dir);
}

TEST_CASE("a key given in an include and in the deck is reported where the deck gives it",
          "[deck]") {
  const fs::path dir = scratch_dir();
  write_file(dir, "frag.yaml", "colour: red\n");
  const auto msgs =
      deck_errors(write_file(dir, "deck.yaml",
                             "include: [frag.yaml]\n" + std::string(kMinimal) + "colour: blue\n")
                      .string());
  INFO(all_lines(msgs));
  REQUIRE(msgs.size() == 1);
  CHECK(msgs[0].find((dir / "deck.yaml").string() + ":8:1: colour: unknown key") == 0);
  fs::remove_all(dir);
}

TEST_CASE("units: signs, .INF and the g/cm3 spelling", "[deck]") {
  CHECK(si("+2 um", Dimension::length) == 2e-6);
  CHECK(si(".INF", Dimension::time) == kInfinity);
  CHECK(si(".Inf", Dimension::time) == kInfinity);
  CHECK(si("2.2 g/cm3", Dimension::density) == Approx(2200.0).epsilon(1e-15));
  // An integer with a + sign is read as digits, beyond the range where a double holds them.
  CHECK(load_minimal({"sample.seed=+9007199254740993"}).config.sample.seed == 9007199254740993u);
}

TEST_CASE("set overrides: blanks around the value, paths with a leading or trailing dot",
          "[deck]") {
  CHECK(load_minimal({"indenter= {enabled: true}"}).config.indenter.enabled);
  const auto msgs = minimal_errors({"sample.spacing.=1", ".sample.spacing=1"});
  INFO(all_lines(msgs));
  CHECK(any_contains(msgs,
                     "--set sample.spacing.=1: expected KEY.PATH=VALUE with KEY.PATH like "
                     "sample.size or boundary[0].velocity, found 'sample.spacing.'"));
  CHECK(any_contains(msgs,
                     "--set .sample.spacing=1: expected KEY.PATH=VALUE with KEY.PATH like "
                     "sample.size or boundary[0].velocity, found '.sample.spacing'"));
  CHECK(msgs.size() == 2);
}

TEST_CASE("group keys: none is no face, fix takes z, velocity wants three", "[deck]") {
  const DeckResult r = load_minimal({"boundary=[{name: g, region: all, fix: [x, z]}]"});
  REQUIRE(r.config.groups.size() == 1);
  CHECK(r.config.groups[0].fix_translation == std::array<bool, 3>{true, false, true});
  const auto msgs =
      minimal_errors({"boundary=[{name: g, region: face, face: none, thickness: 1 um}, "
                      "{name: h, region: all, velocity: 5}]"});
  INFO(all_lines(msgs));
  CHECK(any_contains(msgs,
                     ": boundary[0].face: expected one of: -x, +x, -y, +y, -z, +z, found "
                     "'none'"));
  CHECK(any_contains(msgs,
                     ": boundary[1].velocity: expected a list of 3 velocities (m/s), found "
                     "'5'"));
  CHECK(msgs.size() == 2);
}

TEST_CASE("an error about a key left at its default points at its section", "[deck]") {
  const auto msgs = minimal_errors({"calibrate.radius_ratio_min=1.8"});
  REQUIRE(msgs.size() == 1);
  CHECK(msgs[0] ==
        "--set calibrate.radius_ratio_min=1.8: calibrate.radius_ratio_max: "
        "contradictory settings: expected radius_ratio_max > radius_ratio_min");
}

TEST_CASE("random sample: a bad element count is not also reported as missing", "[deck]") {
  const auto msgs = minimal_errors({"sample.source=random", "sample.elements=0"});
  INFO(all_lines(msgs));
  REQUIRE(msgs.size() == 1);
  CHECK(msgs[0] ==
        "--set sample.elements=0: sample.elements: expected an integer in [1, inf), "
        "found '0'");
}

TEST_CASE("quotes: a backslash ends single-quoted text, an unclosed quoted key is reported",
          "[deck]") {
  const fs::path dir = scratch_dir();
  const DeckResult r = load_deck(
      write_file(dir, "backslash.yaml", "title: 'dir\\'\n" + std::string(kMinimal)).string());
  CHECK(r.config.title == "dir\\");
  const auto msgs =
      deck_errors(write_file(dir, "key.yaml", std::string(kMinimal) + "\"colour: 1\n").string());
  INFO(all_lines(msgs));
  CHECK(any_contains(msgs, (dir / "key.yaml").string() +
                               ":7:1: expected a closing \" for the quoted text that starts "
                               "here, found the end of the file"));
  fs::remove_all(dir);
}

TEST_CASE("an unknown key two insertions away still gets a suggestion", "[deck]") {
  const auto msgs = minimal_errors({"sample.spcng=1"});
  REQUIRE(msgs.size() == 1);
  CHECK(msgs[0] == "--set sample.spcng=1: sample.spcng: unknown key (did you mean 'spacing'?)");
}

TEST_CASE("list samples: cylinder keys, beams of a bad table, radius rows by deck index",
          "[deck]") {
  const auto cyl = minimal_errors({"sample.source=list", "sample.shape=cylinder",
                                   "sample.length=4 um", "sample.list.elements=[[0, 0, 0, 1 um]]"});
  INFO(all_lines(cyl));
  CHECK(any_contains(cyl,
                     "--set sample.source=list: sample.radius: expected a length (m) in "
                     "(0, inf) (required when sample.source is list), found nothing"));
  // A bad row: the beams are not checked against the rows that did read.
  const auto beams = minimal_errors({"sample.source=list",
                                     "sample.list.elements=[[0, 0, 0, 1 um], [x, 0, 0, 1 um]]",
                                     "sample.list.beams=[[0, 1]]"});
  INFO(all_lines(beams));
  REQUIRE(beams.size() == 1);
  CHECK(any_contains(beams, ": sample.list.elements[1][0]: expected a length (m), found 'x'"));
  // A radius error names the row by its index in the deck, not among the rows kept.
  const auto radius = minimal_errors({"sample.list.elements=[[x, 0, 0, 1 um], [0, 0, 0, 0]]"});
  INFO(all_lines(radius));
  CHECK(any_contains(radius, ": sample.list.elements[1][3]: expected a radius > 0, found 0"));
  CHECK(radius.size() == 2);
}

TEST_CASE("output.curves naming a group when none is declared says so", "[deck]") {
  const auto msgs = minimal_errors({"output.curves=[step, \"group_force:x\"]"});
  REQUIRE(msgs.size() == 1);
  CHECK(msgs[0] ==
        "--set output.curves=[step, \"group_force:x\"]: output.curves[1]: expected a "
        "declared boundary group name after 'group_force:' (no groups declared), "
        "found 'x'");
}

TEST_CASE("schema text names required and unset defaults and the vec3 type", "[deck]") {
  const std::string text = schema_text();
  CHECK(text.find("\nbeam.young_modulus\n    type: number, pressure, unit Pa\n"
                  "    default: (required)\n") != std::string::npos);
  CHECK(text.find("\nsample.radius\n    type: number, length, unit m\n    default: (none)\n") !=
        std::string::npos);
  CHECK(text.find("\nsample.size\n    type: vec3, length, unit m\n") != std::string::npos);
}

TEST_CASE("an empty deck file is an empty map: its required keys are missing", "[deck]") {
  const fs::path dir = scratch_dir();
  const fs::path p = write_file(dir, "empty.yaml", "# nothing here\n");
  const auto msgs = deck_errors(p.string());
  INFO(all_lines(msgs));
  CHECK(any_contains(msgs, p.string() + ":1:1: beam.young_modulus: missing required key"));
  CHECK_FALSE(any_contains(msgs, "top level"));
  fs::remove_all(dir);
}

TEST_CASE("a key set with --set over the deck's is reported at the --set", "[deck]") {
  const fs::path dir = scratch_dir();
  const fs::path p = write_file(dir, "colour.yaml", std::string(kMinimal) + "colour: red\n");
  const auto msgs = deck_errors(p.string(), {"colour=blue"});
  REQUIRE(msgs.size() == 1);
  CHECK(msgs[0].find("--set colour=blue: colour: unknown key; expected one of: title, ") == 0);
  fs::remove_all(dir);
}

TEST_CASE("a --set value whose quoted text runs to its end is an error", "[deck]") {
  // With or without a line break after it (yaml-cpp fails without one, and the text was kept
  // as written, quote included); the value is shown on one line.
  const auto msgs = minimal_errors({"title=\"abc\n", "sample.seed='7", "beam.radius_ratio=0.5"});
  INFO(all_lines(msgs));
  REQUIRE(msgs.size() == 2);
  CHECK(msgs[0] ==
        "--set title=\"abc\\n: title: expected a closing \" for the quoted text that "
        "starts the value, found the end of the value");
  CHECK(msgs[1] ==
        "--set sample.seed='7: sample.seed: expected a closing ' for the quoted text "
        "that starts the value, found the end of the value");
  // Closed quotes, escaped ones inside, are values.
  CHECK(load_minimal({"title='it''s'"}).config.title == "it's");
  CHECK(load_minimal({"title=\"a \\\"b\\\"\""}).config.title == "a \"b\"");
}

TEST_CASE("two includes may share a fragment, empty sections and lists are left out", "[deck]") {
  const fs::path dir = scratch_dir();
  write_file(dir, "leaf.yaml", "material: {poisson_ratio: 0.2}\n");
  write_file(dir, "common.yaml", "include: [leaf.yaml]\nmaterial: {density: 2500}\n");
  write_file(dir, "a.yaml", "include: [common.yaml]\nbeam: {young_modulus: 1 GPa}\n");
  write_file(dir, "b.yaml", "include: [common.yaml]\nbeam: {radius_ratio: 0.4}\n");
  const DeckResult r =
      load_deck(write_file(dir, "deck.yaml",
                           "include: [a.yaml, b.yaml]\nsample: {size: [1, 1, 1], spacing: 0.1}\n"
                           "boundary:\nindenter:\n")
                    .string());
  CHECK(r.config.material.density == 2500.0);
  CHECK(r.config.material.poisson_ratio == 0.2);
  CHECK(r.config.beam.young_modulus == 1e9);
  CHECK(r.config.beam.radius_ratio == 0.4);
  CHECK(r.config.groups.empty());
  CHECK_FALSE(r.config.indenter.enabled);
  fs::remove_all(dir);
}

TEST_CASE("a sample whose volume leaves double precision is refused at its size key", "[deck]") {
  const fs::path dir = scratch_dir();
  const fs::path p = write_file(dir, "tiny.yaml",
                                "sample:\n"
                                "  source: random\n"
                                "  shape: cylinder\n"
                                "  radius: 1e-300 m\n"
                                "  length: 40 um\n"
                                "  elements: 2000\n"
                                "beam:\n"
                                "  young_modulus: 100 GPa\n"
                                "  radius_ratio: 0.5\n");
  const auto msgs = deck_errors(p.string());
  INFO(all_lines(msgs));
  CHECK(any_contains(msgs, p.string() + ":4:11: sample.radius: the cylinder's volume, 0 m^3, is "
                                        "out of the range of double precision numbers"));
  fs::remove_all(dir);
}

// Every declared key of the shipped decks, set to hostile values (wrong types, YAML syntax,
// non-finite and out-of-range numbers, bad units, huge integers, other keys' words): the
// deck loads, or it is refused with deck errors that each name their place and key. Nothing
// else may escape (another exception type would exit 1, a crash worse). For an accepted
// random sample the plan the builder starts from is also sound: a positive finite mean radius
// (a cylinder of radius 1e-300 m was accepted with volume 0 and its packing never ended).
TEST_CASE("every deck key with hostile values loads or gives located deck errors", "[deck]") {
  const std::string source = GRANOSIM_SOURCE_DIR;
  const std::vector<std::string> values = {"-1",         "0",
                                           "-0",         "0.5",
                                           "3",          "1e400",
                                           "-1e400",     "nan",
                                           ".nan",       ".inf",
                                           "-.inf",      "inf",
                                           "1e-300",     "1e300",
                                           "1e-100",     "1e100",
                                           "2147483648", "99999999999999999999",
                                           "abc",        "",
                                           "~",          "null",
                                           "true",       "[]",
                                           "[1,2]",      "[1,2,3]",
                                           "[-1,-1,-1]", "[0,0,0]",
                                           "[[1]]",      "{a: 1}",
                                           "[",          "]",
                                           "{",          "'",
                                           "\"",         "&a 1",
                                           "*a",         "!!binary x",
                                           "- 1",        "1 furlong",
                                           "'-5 GPa'",   "'1e-30 s'",
                                           "'1 m'",      "0x10",
                                           "cylinder",   "random",
                                           "file",       "list",
                                           "delaunay",   "hydrostatic",
                                           "rankine",    "local",
                                           "auto",       "tensile",
                                           "torsion",    "[x, y, z]"};
  std::size_t loaded = 0, refused = 0;
  for (const char* deck : {"/decks/indentation_quick.yaml", "/decks/tensile.yaml"}) {
    const std::string path = source + deck;
    for (const KeyInfo& key : deck_keys()) {
      if (key.path.find("[]") != std::string::npos) continue;  // list items: boundary[0].KEY
      for (const std::string& v : values) {
        const std::string set = key.path + "=" + v;
        try {
          const DeckResult r = load_deck(path, {set});
          ++loaded;
          const SampleSpec& s = r.config.sample;
          if (s.source == SampleSource::random) {
            INFO(deck << " --set " << set);
            const detail::RandomPlan plan = detail::plan_random(s);
            CHECK(plan.count >= 8);
            CHECK(plan.mean_radius > 0.0);
            CHECK(std::isfinite(plan.mean_radius));
          }
        } catch (const DeckError& e) {
          ++refused;
          INFO(deck << " --set " << set);
          REQUIRE_FALSE(e.messages.empty());
          for (const std::string& m : e.messages) {
            INFO(m);
            // At the --set (or at the deck's line for a cross-key check) and with a key path.
            CHECK((m.rfind("--set ", 0) == 0 || m.rfind(path + ":", 0) == 0));
          }
        } catch (const std::exception& e) {
          FAIL(deck << " --set " << set << ": " << typeid(e).name() << ": " << e.what());
        }
      }
    }
  }
  INFO(loaded << " loaded, " << refused << " refused");
  CHECK(loaded > 500);
  CHECK(refused > 5000);
}

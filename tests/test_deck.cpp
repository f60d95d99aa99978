// Deck loading: units, defaults, includes, overrides, resolved text, schema, bad decks.
#include <catch2/catch.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>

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
  auto si = [](const char* text, Dimension dim) {
    const QuantityParse q = parse_quantity(text, dim);
    INFO(text << ": " << q.error);
    REQUIRE(q.ok);
    return q.value;
  };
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

TEST_CASE("later includes win over earlier ones; --set can add sections", "[deck]") {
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

TEST_CASE("quoted text with escaped quotes is closed; an unclosed one is an error", "[deck]") {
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

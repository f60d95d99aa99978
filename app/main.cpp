// granosim: the thin command-line front end (DESIGN.md 1). Parses, dispatches, maps errors
// to exit codes: 0 success, 1 internal error, 2 bad input, 3 numerical failure, 4 calibrate
// did not converge, 130 / 143 interrupted by SIGINT / SIGTERM.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "core/state/error.hpp"
#include "io/calibrate.hpp"
#include "io/deck.hpp"
#include "io/runner.hpp"
#include "io/schema.hpp"

namespace {

struct Args {
  std::string deck;
  std::vector<std::string> overrides;
  granosim::RunOptions opt;
};

// --threads: a whole number, 1 or more (CLI11's PositiveNumber names its range up to the
// largest double in its message).
const CLI::Validator kThreadCount(
    [](std::string& s) -> std::string {
      std::size_t end = 0;
      long v = 0;
      try {
        v = std::stol(s, &end);
      } catch (const std::exception&) {
        end = 0;
      }
      if (end == 0 || end != s.size() || v < 1 || v > 1024)
        return "expected a whole number of threads from 1 to 1024, found '" + s + "'";
      return {};
    },
    "1..1024");

void add_common(CLI::App* cmd, Args& a, bool with_out) {
  cmd->add_option("deck", a.deck, "YAML deck")->required();
  // One KEY=VALUE per --set (repeat the option for more), so that a deck written after it
  // is the deck and not a second override.
  cmd->add_option("--set", a.overrides, "Override a deck key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  if (with_out) {
    // An empty --out (an unset shell variable) is refused, not read as the default folder.
    cmd->add_option("--out", a.opt.out_dir, "Output directory (default out/<deck name>)")
        ->check(CLI::Validator(
            [](std::string& s) -> std::string {
              return s.empty() ? "expected a directory path, found an empty value" : "";
            },
            "DIR"));
    cmd->add_option("--threads", a.opt.threads,
                    "OpenMP threads (default: OMP_NUM_THREADS if set, else all cores)")
        ->check(kThreadCount);
    cmd->add_flag("--quiet", a.opt.quiet, "No progress line");
  }
}

int dispatch(int argc, char** argv) {
  CLI::App app{"granosim: DEM simulation of brittle fracture in silica glass (cohesive beams)"};
  app.set_version_flag("--version", std::string("granosim ") + GRANOSIM_VERSION);
  app.require_subcommand(1);
  Args a;
  auto* run = app.add_subcommand("run", "Run a deck");
  add_common(run, a, true);
  auto* check = app.add_subcommand("check", "Validate a deck and print it resolved (SI)");
  add_common(check, a, false);
  auto* sample = app.add_subcommand("sample", "Build the deck's sample and save it to HDF5");
  add_common(sample, a, true);
  auto* calibrate =
      app.add_subcommand("calibrate", "Fit beam parameters to macroscopic targets (tensile)");
  add_common(calibrate, a, true);
  app.add_subcommand("schema", "List every deck key: type, unit, default, range, meaning");

  // The first word names the subcommand: an unknown one is named as such (CLI11 would say
  // that a subcommand is required).
  const std::vector<std::string> names = {"run", "check", "sample", "calibrate", "schema"};
  if (argc > 1 && argv[1][0] != '-' &&
      std::find(names.begin(), names.end(), std::string(argv[1])) == names.end()) {
    std::cerr << "granosim: error: unknown subcommand '" << argv[1]
              << "' (expected run, check, sample, calibrate or schema; see --help)\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // Worded like granosim's other errors (CLI11 would print the bare message).
    std::cerr << "granosim: error: " << e.what() << " (see granosim --help)\n";
    return 2;
  }

  if (app.got_subcommand("schema")) {
    std::cout << granosim::schema_text();
    return 0;
  }
  const granosim::DeckResult deck = granosim::load_deck(
      a.deck, a.overrides,
      calibrate->parsed() ? granosim::DeckUse::calibrate : granosim::DeckUse::run);
  for (const std::string& w : deck.warnings) std::cerr << "granosim: warning: " << w << "\n";
  if (check->parsed()) {
    std::cout << deck.resolved_text;
    return 0;
  }
  if (sample->parsed()) return granosim::sample_config(deck.config, a.deck, a.opt);
  if (calibrate->parsed()) {
    std::string cmd = "granosim";
    for (int k = 1; k < argc; ++k) cmd += std::string(" ") + argv[k];
    return granosim::calibrate_config(deck.config, a.deck, cmd, a.opt);
  }
  return granosim::run_config(deck.config, a.deck, a.opt);
}

// What was printed must have reached its destination (a full disk, a closed pipe). A write
// that failed at an earlier flush (the run header, calibrate's progress lines) leaves the
// stream's error flag set, so the flag is checked as well as this last flush. A failure is
// said on stderr; it turns success into exit code 2 and leaves another code as it is.
int finish(int code) {
  std::cout.flush();
  const bool flushed = static_cast<bool>(std::cout) && std::fflush(stdout) == 0;
  if (flushed && !std::ferror(stdout)) return code;
  std::cerr << "granosim: error: cannot write to standard output\n";
  return code == 0 ? 2 : code;
}

}  // namespace

int main(int argc, char** argv) {
  // Idle OpenMP threads spin briefly, then sleep, unless the user chose a policy. libgomp
  // reads its environment before main() runs, so the choice is made by running this binary
  // again with it set. Measured on scripts/bench's deck at 2 threads on this 2-core machine
  // (medians): libgomp's default spin (about 3 ms) is 8 % faster than sleeping at once on
  // one run, but with two such runs at once (batch jobs, CI, a busy workstation) the
  // spinning threads steal the cores the others need: 1.6–3.2 x the wall time of sleeping
  // at once. 10 000 spins cost 5 % there. Results do not change.
  if (!std::getenv("OMP_WAIT_POLICY") && !std::getenv("GOMP_SPINCOUNT")) {
    setenv("OMP_WAIT_POLICY", "passive", 1);
    setenv("GOMP_SPINCOUNT", "10000", 1);
    execv("/proc/self/exe", argv);  // returns only on failure: go on with libgomp's defaults
  }
  try {
    return finish(dispatch(argc, argv));
  } catch (const granosim::UserError& e) {
    std::cerr << "granosim: error: " << e.what() << "\n";
    return finish(2);
  } catch (const granosim::NumericalError& e) {
    std::cerr << "granosim: numerical failure: " << e.what() << "\n";
    return finish(3);
  } catch (const std::bad_alloc&) {
    // Before the output directory exists (everything that reads or builds the input comes
    // first), so nothing is half-written.
    std::cerr << "granosim: error: out of memory: the input needs more memory than this process "
                 "can have (fewer elements, or a machine with more memory)\n";
    return finish(2);
  } catch (const std::exception& e) {
    std::cerr << "granosim: " << e.what() << "\n";
    return finish(1);
  }
}

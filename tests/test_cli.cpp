// End-to-end tests of the granosim binary: decks check, bad input exit codes, outputs,
// determinism across thread counts, the stability guard, deck regression.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "cli_support.hpp"
#include "io/csv.hpp"
#include "io/deck.hpp"
#include "regression_args.hpp"
#include "support.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kSource = GRANOSIM_SOURCE_DIR;

using granosim::test::run_cli;

std::string scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("granosim_test_" + name);
  fs::remove_all(d);
  return d.string();
}

using granosim::test::slurp;

}  // namespace

TEST_CASE("cli: --version and schema", "[cli]") {
  auto v = run_cli("--version");
  CHECK(v.code == 0);
  CHECK_THAT(v.output, Catch::Contains("granosim"));
  auto s = run_cli("schema");
  CHECK(s.code == 0);
  CHECK_THAT(s.output, Catch::Contains("beam.young_modulus"));
  CHECK_THAT(s.output, Catch::Contains("boundary[].velocity"));
}

TEST_CASE("cli: every shipped deck passes granosim check", "[cli][decks]") {
  int n = 0;
  for (const auto& entry : fs::recursive_directory_iterator(kSource + "/decks")) {
    if (entry.path().extension() != ".yaml") continue;
    if (entry.path().parent_path().filename() == "materials") continue;  // fragments
    INFO(entry.path().string());
    auto r = run_cli("check " + entry.path().string());
    INFO(r.output);
    CHECK(r.code == 0);
    ++n;
  }
  CHECK(n >= 1);
}

TEST_CASE("cli: bad decks exit with code 2 and write nothing", "[cli][decks]") {
  int n = 0;
  for (const auto& entry : fs::directory_iterator(kSource + "/tests/decks/bad")) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string out = scratch("bad_" + entry.path().stem().string());
    INFO(entry.path().string());
    auto r = run_cli("run " + entry.path().string() + " --quiet --out " + out);
    INFO(r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("error"));
    CHECK_FALSE(fs::exists(out));
    ++n;
  }
  CHECK(n >= 10);
}

TEST_CASE("cli: bad command line and missing deck exit with code 2", "[cli]") {
  CHECK(run_cli("run").code == 2);
  CHECK(run_cli("frobnicate").code == 2);
  auto r = run_cli("run /nonexistent/deck.yaml");
  CHECK(r.code == 2);
  CHECK_THAT(r.output, Catch::Contains("/nonexistent/deck.yaml"));
  auto s =
      run_cli("run " + kSource + "/decks/bar_pull.yaml --set beam.young_modulus=\"3 furlong\"");
  CHECK(s.code == 2);
  CHECK_THAT(s.output, Catch::Contains("furlong"));
}

TEST_CASE("cli: run writes CSV, HDF5 + XDMF and summary, fields read back", "[cli][output]") {
  const std::string out = scratch("outputs");
  auto r = run_cli("run " + kSource +
                   "/decks/bar_pull.yaml --quiet --set stop.max_steps=600 "
                   "--set output.field_every=300 --out " +
                   out);
  INFO(r.output);
  REQUIRE(r.code == 0);
  for (const char* f : {"curves.csv", "fields.h5", "fields.xmf", "summary.yaml"})
    CHECK(fs::exists(fs::path(out) / f));
  std::vector<std::string> cols;
  auto rows = granosim::read_csv(out + "/curves.csv", cols);
  CHECK(rows.size() == 7);  // steps 0, 100, ..., 600
  CHECK(cols[1] == "time_s");
  // Read the fields back with h5py (Debian python3-h5py): 3 snapshots, shapes and ids.
  const std::string py =
      "/usr/bin/python3 -c \"import h5py,sys,numpy as np\n"
      "f=h5py.File('" +
      out +
      "/fields.h5','r')\n"
      "s=sorted(f['snapshots'].keys())\n"
      "assert len(s)==3, s\n"
      "g=f['snapshots'][s[-1]]\n"
      "n=g['position'].shape[0]\n"
      "assert g['position'].shape==(n,3) and g['radius'].shape==(n,)\n"
      "assert g['orientation'].shape==(n,4) and g['beams'].shape[1]==2\n"
      "assert np.all(np.isfinite(g['position'][:]))\n"
      "assert int(g.attrs['step'])==600\n"
      "assert 'bar_pull' in str(f['meta'].attrs['deck']) or len(str(f['meta'].attrs['deck']))>0\n"
      "\"";
  CHECK(std::system(py.c_str()) == 0);

  // A rerun into the same directory leaves no output of the earlier run beside its own: the
  // files it does not write (here the fields, and logs of other scenes) are removed; files
  // that are not run outputs are kept.
  for (const char* f : {"test.csv", "critical_elements.csv", "broken_beams.csv", "notes.txt",
                        "sample.h5", "beam_directions.csv"})
    std::ofstream(fs::path(out) / f) << "earlier\n";
  r = run_cli("run " + kSource +
              "/decks/bar_pull.yaml --quiet --set stop.max_steps=200 --set output.fields=false "
              "--out " +
              out);
  INFO(r.output);
  REQUIRE(r.code == 0);
  for (const char* f : {"test.csv", "critical_elements.csv", "broken_beams.csv", "fields.h5",
                        "fields.xmf", "beam_directions.csv"})
    CHECK_FALSE(fs::exists(fs::path(out) / f));
  CHECK(slurp(out + "/notes.txt") == "earlier\n");
  CHECK(slurp(out + "/sample.h5") == "earlier\n");
  CHECK(granosim::read_csv(out + "/curves.csv", cols).size() == 3);  // steps 0, 100, 200
  for (const char* f :
       {"cardinal_histogram.csv", "radius_histogram.csv", "direction_histogram.csv"})
    CHECK(fs::exists(fs::path(out) / f));  // the sample's distributions, with every run

  // A directory where a run writes a file: refused before the earlier outputs are removed.
  fs::create_directories(fs::path(out) / "fields.h5");
  r = run_cli("run " + kSource + "/decks/bar_pull.yaml --quiet --set stop.max_steps=100 --out " +
              out);
  CHECK(r.code == 2);
  CHECK_THAT(r.output,
             Catch::Contains("fields.h5: exists and is not a regular file (a directory)"));
  CHECK(granosim::read_csv(out + "/curves.csv", cols).size() == 3);  // the earlier run's
}

TEST_CASE("cli: a moving group that overlaps another is warned about", "[cli]") {
  // bar_pull's clamp widened to the whole bar takes in the grip's elements: there the grip's
  // motion wins and the clamp does nothing, which the run says. Its own groups do not meet.
  const std::string out = scratch("overlap");
  const auto bar = [&](const std::string& set) {
    return run_cli("run " + kSource + "/decks/bar_pull.yaml --quiet --set stop.max_steps=10 " +
                   set + " --out " + out);
  };
  const auto plain = bar("");
  INFO(plain.output);
  REQUIRE(plain.code == 0);
  CHECK_THAT(plain.output, !Catch::Contains("warning"));
  const auto wide = bar("--set \"boundary[0].thickness=1 m\"");
  INFO(wide.output);
  REQUIRE(wide.code == 0);
  CHECK_THAT(wide.output, Catch::Contains("warning: boundary groups 'clamp' and 'grip' share "));
  CHECK_THAT(wide.output, Catch::Contains("there 'grip' imposes its motion"));
}

TEST_CASE("cli: the stress field is written under every criterion", "[cli][output]") {
  // bar_pull for 300 steps (the grip pulling: the bar is stretched), one snapshot at the
  // end. The hydrostatic criterion forms the mean stress itself; with rankine or none the
  // field writer forms it from the same beam loads. Thresholds far above the bar's stress:
  // nothing breaks, so the three runs have the same state and must write the same field.
  std::vector<std::string> dirs;
  for (const char* crit : {"none", "rankine", "hydrostatic"}) {
    const std::string out = scratch(std::string("stress_field_") + crit);
    const auto r = run_cli("run " + kSource +
                           "/decks/bar_pull.yaml --quiet --set stop.max_steps=300"
                           " --set output.field_every=300 --set failure.criterion=" +
                           crit +
                           " --set failure.rankine_threshold=1e15 --set "
                           "failure.hydrostatic_threshold=1e15 --out " +
                           out);
    INFO(crit << ": " << r.output);
    REQUIRE(r.code == 0);
    dirs.push_back(out);
  }
  const std::string py =
      "/usr/bin/python3 -c \"import h5py,numpy as np\n"
      "m=[h5py.File(d+'/fields.h5','r')['snapshots/000300/mean_stress'][:] for d in ['" +
      dirs[0] + "','" + dirs[1] + "','" + dirs[2] +
      "']]\n"
      "assert np.all(np.isfinite(m[0]))\n"
      "assert np.max(np.abs(m[0]))>1e5, np.max(np.abs(m[0]))\n"
      "assert np.array_equal(m[0],m[2]) and np.array_equal(m[1],m[2])\n"
      "\"";
  CHECK(std::system(py.c_str()) == 0);
}

// app/main.cpp: without a user choice, idle OpenMP threads spin briefly then sleep (set by
// running the binary again, since libgomp reads its environment before main); a user's
// OMP_WAIT_POLICY is kept. summary.yaml records what the run had.
TEST_CASE("cli: the OpenMP wait policy is bounded spinning unless the user sets one", "[cli]") {
  const std::string bin = GRANOSIM_BINARY;
  const auto summary_with = [&](const std::string& env, const std::string& name) {
    const std::string out = scratch(name);
    const std::string cmd = "env " + env + " " + bin + " run " + kSource +
                            "/decks/bar_pull.yaml --quiet --set stop.max_steps=10 --out " + out +
                            " > /dev/null 2>&1";
    REQUIRE(std::system(cmd.c_str()) == 0);
    std::ifstream f(out + "/summary.yaml");
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  const std::string unset = summary_with("-u OMP_WAIT_POLICY -u GOMP_SPINCOUNT", "wait_unset");
  CHECK_THAT(unset, Catch::Contains("omp_wait_policy: \"passive\""));
  CHECK_THAT(unset, Catch::Contains("gomp_spincount: \"10000\""));
  const std::string user = summary_with("-u GOMP_SPINCOUNT OMP_WAIT_POLICY=active", "wait_user");
  CHECK_THAT(user, Catch::Contains("omp_wait_policy: \"active\""));
  CHECK_THAT(user, Catch::Contains("gomp_spincount: \"unset\""));
}

TEST_CASE("cli: identical curves for 1 and 2 threads", "[cli][determinism]") {
  std::string csv[2];
  for (int t = 1; t <= 2; ++t) {
    const std::string out = scratch("threads" + std::to_string(t));
    auto r = run_cli("run " + kSource +
                     "/decks/bar_pull.yaml --quiet --set stop.max_steps=1500 "
                     "--set output.fields=false --threads " +
                     std::to_string(t) + " --out " + out);
    REQUIRE(r.code == 0);
    csv[t - 1] = slurp(out + "/curves.csv");
  }
  CHECK(csv[0].size() > 100);
  CHECK(csv[0] == csv[1]);
}

namespace {

// summary.yaml without the lines that describe the machine rather than the result (thread
// count, OpenMP settings, wall time, speeds, memory).
std::string summary_results(const std::string& path) {
  std::istringstream in(slurp(path));
  std::string line, kept;
  const std::vector<std::string> machine = {
      "threads:",          "omp_wait_policy:",       "gomp_spincount:", "wall_time_s:",
      "steps_per_second:", "bond_steps_per_second:", "peak_memory_MB:", "build_time_s:"};
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(' ');
    const std::string body = first == std::string::npos ? "" : line.substr(first);
    bool skip = false;
    for (const auto& key : machine) skip = skip || body.rfind(key, 0) == 0;
    if (!skip) kept += line + "\n";
  }
  return kept;
}

}  // namespace

TEST_CASE("cli: cracking runs give identical outputs for 1 and 2 threads", "[cli][determinism]") {
  // The paths the elastic bar_pull case above does not take: elements turning critical and
  // beams breaking in parallel passes, the indenter's contact forces, the support's
  // reactions in the element stress, the measurements of a cracked run. A 10 x 7 x 10 um
  // block of 1 750 elements (the quick deck's element size) cracks after about 7 700 steps
  // (hydrostatic: 17 critical elements by step 12 000, about 4 s a run here); the Rankine
  // deck breaks about 600 beams; the tensile deck on 5 000 elements runs to failure (about
  // 540 critical elements, 3 s).
  struct Case {
    const char* name;
    std::string args;
    std::vector<std::string> files;
  };
  const std::string small_block =
      " --set 'sample.size=[\"10 um\", \"7 um\", \"10 um\"]' --set sample.elements=1750"
      " --set stop.max_steps=12000";
  const Case cases[] = {
      {"indentation_hydrostatic",
       "/decks/indentation_quick.yaml" + small_block,
       {"curves.csv", "critical_elements.csv", "broken_beams.csv"}},
      {"indentation_rankine",
       "/decks/indentation_rankine.yaml" + small_block,
       {"curves.csv", "broken_beams.csv"}},
      {"tensile_failure",
       "/decks/tensile.yaml --set sample.elements=5000 --set sample.seed=31",
       {"curves.csv", "test.csv", "critical_elements.csv", "broken_beams.csv"}},
  };
  for (const Case& c : cases) {
    DYNAMIC_SECTION(c.name) {
      std::string out[2];
      for (int t = 1; t <= 2; ++t) {
        out[t - 1] = scratch(std::string("cracking_") + c.name + "_" + std::to_string(t));
        const auto r =
            run_cli("run " + kSource + c.args + " --quiet --set output.fields=false --threads " +
                    std::to_string(t) + " --out " + out[t - 1]);
        INFO(r.output);
        REQUIRE(r.code == 0);
      }
      // It cracked (header line plus events).
      const std::string events = slurp(out[0] + "/broken_beams.csv");
      CHECK(std::count(events.begin(), events.end(), '\n') > 10);
      for (const auto& f : c.files) {
        INFO(c.name << ": " << f);
        const std::string one = slurp(out[0] + "/" + f);
        CHECK(one.size() > 100);
        CHECK(one == slurp(out[1] + "/" + f));
      }
      const std::string s1 = summary_results(out[0] + "/summary.yaml");
      CHECK_THAT(s1, Catch::Contains("broken_beams"));
      CHECK(s1 == summary_results(out[1] + "/summary.yaml"));
    }
  }
}

// io/runner.cpp: SIGINT and SIGTERM end the run at the next step like a stop condition, with
// the last curve row, a final snapshot and summary.yaml written; exit 128 + signal number.
TEST_CASE("cli: SIGINT and SIGTERM end a run with complete outputs", "[cli][signal]") {
  for (const auto& [name, number] : {std::pair<std::string, int>{"SIGTERM", 15}, {"SIGINT", 2}}) {
    INFO(name);
    const std::string out = scratch("signal_" + name);
    // Python sends the signal once the run writes curve rows (the time loop has started).
    const std::string py =
        "/usr/bin/python3 -c \"import subprocess,time,os,sys\n"
        "p=subprocess.Popen(['" GRANOSIM_BINARY "','run','" +
        kSource +
        "/decks/bar_pull.yaml','--quiet','--set','stop.max_steps=100000000',"
        "'--out','" +
        out +
        "'])\n"
        "c='" +
        out +
        "/curves.csv'\n"
        "t=time.time()\n"
        "while (not os.path.exists(c) or open(c).read().count(chr(10))<3)"
        " and time.time()-t<60: time.sleep(0.05)\n"
        "p.send_signal(" +
        std::to_string(number) +
        ")\n"
        "sys.exit(p.wait(timeout=60))\"";
    const auto r = granosim::test::run_shell(py);
    INFO(r.output);
    CHECK(r.code == 128 + number);
    CHECK_THAT(r.output, Catch::Contains("interrupted by signal " + std::to_string(number) + " (" +
                                         name + ") at step"));
    const std::string summary = slurp(out + "/summary.yaml");
    CHECK_THAT(summary, Catch::Contains("status: \"interrupted\""));
    CHECK_THAT(summary, Catch::Contains("stop_reason: \"interrupted\""));
    // The curve ends with the last step, which the summary names, and the fields file holds
    // its snapshot and closes properly (h5py opens it).
    std::vector<std::string> cols;
    const auto rows = granosim::read_csv(out + "/curves.csv", cols);
    REQUIRE(rows.size() >= 3);
    const auto last = static_cast<long long>(rows.back()[0]);
    CHECK(last < 100000000);
    CHECK_THAT(summary, Catch::Contains("  steps: " + std::to_string(last) + "\n"));
    const std::string h5 =
        "/usr/bin/python3 -c \"import h5py\n"
        "f=h5py.File('" +
        out +
        "/fields.h5','r')\n"
        "assert int(f['snapshots'][sorted(f['snapshots'])[-1]].attrs['step'])==" +
        std::to_string(last) + "\"";
    CHECK(std::system(h5.c_str()) == 0);
  }
}

// The logs that grow with a run (test.csv, the failure events) are written at every output
// step, as curves.csv: a run killed outright (SIGKILL, a node lost) keeps them so far.
TEST_CASE("cli: a killed run keeps its test records and failure events so far", "[cli][signal]") {
  const std::string out = scratch("killed");
  // An earlier run's summary in the directory: removed before the run, so that it cannot
  // pass for the killed run's.
  fs::create_directories(out);
  std::ofstream(out + "/summary.yaml") << "run: {status: completed}\n";
  REQUIRE(fs::exists(out + "/summary.yaml"));
  // Python kills the run (5 000-element tensile test to failure) as soon as a critical
  // element is on file while the run is still going, and fails if it ended first.
  const std::string py =
      "/usr/bin/python3 -c \"import subprocess,time,os,sys\n"
      "p=subprocess.Popen(['" GRANOSIM_BINARY "','run','" +
      kSource +
      "/decks/tensile.yaml','--quiet','--set','sample.elements=5000','--set','sample.seed=31',"
      "'--set','output.fields=false','--threads','1','--out','" +
      out +
      "'])\n"
      "c='" +
      out +
      "/critical_elements.csv'\n"
      "t=time.time()\n"
      "while (not os.path.exists(c) or open(c).read().count(chr(10))<2)"
      " and p.poll() is None and time.time()-t<120: time.sleep(0.02)\n"
      "running=p.poll() is None\n"
      "p.kill()\n"
      "p.wait()\n"
      "sys.exit(0 if running else 5)\"";
  const auto r = granosim::test::run_shell(py);
  INFO(r.output);
  REQUIRE(r.code == 0);  // killed while running, with a critical element on file
  CHECK_FALSE(fs::exists(fs::path(out) / "summary.yaml"));
  std::vector<std::string> cols;
  const auto test = granosim::read_csv(out + "/test.csv", cols);
  CHECK(cols[3] == "load_N");
  CHECK(test.size() > 10);
  // The columns hold what they name: the stress is the load over the deck's cross-section
  // (radius 10 um), and the imbalance (half the difference of the grips' loads) is not the load.
  REQUIRE(cols[5] == "stress_Pa");
  const double area = std::numbers::pi * 1e-5 * 1e-5;
  bool differ = false;
  for (const auto& row : test) {
    CHECK(row[5] == Approx(row[3] / area).epsilon(1e-12));
    CHECK(row[4] >= 0.0);
    differ = differ || row[4] != std::abs(row[3]);
  }
  CHECK(differ);
  const auto critical = granosim::read_csv(out + "/critical_elements.csv", cols);
  CHECK(critical.size() >= 1);
  const auto broken = granosim::read_csv(out + "/broken_beams.csv", cols);
  CHECK(broken.size() >= critical.size());
  // Whole rows only: every file ends with its newline.
  for (const char* f : {"test.csv", "critical_elements.csv", "broken_beams.csv", "curves.csv"})
    CHECK(slurp(out + "/" + f).back() == '\n');
}

// A mechanical test that blows up keeps its records to the blow-up, and summary.yaml the
// time loop's figures; the test's load column carries its unit (N.m in bending).
TEST_CASE("cli: an unstable mechanical test keeps its records and run figures", "[cli][guard]") {
  for (const char* deck : {"tensile", "bending"}) {
    INFO(deck);
    const std::string out = scratch(std::string("unstable_test_") + deck);
    const auto r = run_cli("run " + kSource + "/decks/" + deck +
                           ".yaml --quiet --set sample.elements=2000 --set integrator.safety=0.9 "
                           "--set stop.max_steps=3000 --set output.fields=false --out " +
                           out);
    INFO(r.output);
    REQUIRE(r.code == 3);
    std::vector<std::string> cols;
    const auto rows = granosim::read_csv(out + "/test.csv", cols);
    CHECK(rows.size() >= 2);
    CHECK(cols[3] == (std::string(deck) == "tensile" ? "load_N" : "load_Nm"));
    CHECK(cols[4] == (std::string(deck) == "tensile" ? "imbalance_N" : "imbalance_Nm"));
    const std::string summary = slurp(out + "/summary.yaml");
    CHECK_THAT(summary, Catch::Contains("status: \"numerical_failure\""));
    for (const char* key : {"  wall_time_s: ", "  steps_per_second: ", "  bond_steps_per_second: ",
                            "  peak_memory_MB: ", "  simulated_time_s: ", "test:\n  records: "})
      CHECK_THAT(summary, Catch::Contains(key));
    // No modulus or strength fitted to the blown-up records.
    CHECK_THAT(summary, !Catch::Contains("peak_stress_Pa") && !Catch::Contains("modulus_Pa"));
  }
}

TEST_CASE("cli: a time step above the stability limit exits with code 3", "[cli][guard]") {
  const std::string out = scratch("unstable");
  auto r = run_cli("run " + kSource +
                   "/decks/bar_pull.yaml --quiet --set integrator.time_step=\"2 ns\" "
                   "--set stop.max_steps=5000 --out " +
                   out);
  INFO(r.output);
  CHECK(r.code == 3);
  CHECK_THAT(r.output, Catch::Contains("time step"));
  CHECK(fs::exists(fs::path(out) / "fields.h5"));  // last snapshot written
  const std::string curves = slurp(out + "/curves.csv");
  CHECK(curves.find("nan") == std::string::npos);
  CHECK(curves.find("inf") == std::string::npos);
}

TEST_CASE("cli: a blow-up between two guard checks writes no curve row or snapshot from it",
          "[cli][guard]") {
  // Curves every 7 steps and snapshots every 10, the guard every 100 (its default): the guard
  // also runs before each output, so the run stops with code 3 at the first output after the
  // blow-up. With the default step of 100 the state is NaN by the time it is checked: that
  // state is not written (the last snapshot on file is from before the blow-up).
  for (const char* extra : {" --set output.curve_every=7 --set output.field_every=10", ""}) {
    const std::string out = scratch("unstable_between");
    auto r = run_cli("run " + kSource +
                     "/decks/bar_pull.yaml --quiet --set integrator.time_step=1e-6 "
                     "--set stop.max_steps=300" +
                     std::string(extra) + " --out " + out);
    INFO(r.output);
    CHECK(r.code == 3);
    CHECK_THAT(r.output, Catch::Contains("numerical instability"));
    const std::string curves = slurp(out + "/curves.csv");
    CHECK(curves.find("nan") == std::string::npos);
    CHECK(curves.find("inf") == std::string::npos);
    CHECK_THAT(slurp(out + "/summary.yaml"), Catch::Contains("numerical_failure"));
    // Every number in every snapshot is finite.
    const auto check = granosim::test::run_shell(
        "/usr/bin/python3 -c \"import h5py, numpy as np; f = h5py.File('" + out +
        "/fields.h5', 'r'); bad = []; f.visititems(lambda n, d: "
        "bad.append(n) if isinstance(d, h5py.Dataset) and d.dtype.kind "
        "== 'f' and not np.isfinite(d[()]).all() else None); "
        "print('snapshots', len(f['snapshots']), 'nonfinite', len(bad))\"");
    INFO(check.output);
    CHECK_THAT(check.output, Catch::Contains("nonfinite 0"));
  }
}

// An explicit list sample (paper-free small cases): its shape gives the volume fraction and
// so the element density. A shape too small for the elements is a deck error, not a run.
TEST_CASE("cli: a list sample runs, a shape smaller than its elements is refused",
          "[cli][sample]") {
  const std::string dir = scratch("list_sample");
  fs::create_directories(dir);
  const std::string deck = dir + "/list.yaml";
  std::ofstream(deck)
      << "sample:\n"
         "  source: list\n"
         "  size: [3 um, 3 um, 3 um]\n"
         "  list:\n"
         "    elements: [[0, 0, 0, 0.5 um], [1 um, 0, 0, 0.5 um], [0, 1 um, 0, 0.5 um]]\n"
         "    beams: [[0, 1], [1, 2], [0, 2]]\n"
         "beam: {young_modulus: 72.5 GPa, radius_ratio: 0.5}\n"
         "stop: {max_steps: 50}\n";
  auto ok = run_cli("run " + deck + " --quiet --out " + dir + "/ok");
  INFO(ok.output);
  CHECK(ok.code == 0);
  CHECK_THAT(slurp(dir + "/ok/summary.yaml"), Catch::Contains("elements: 3"));
  auto tiny = run_cli("run " + deck + " --quiet --set \"sample.size=[1 nm, 1 nm, 1 nm]\" --out " +
                      dir + "/tiny");
  INFO(tiny.output);
  CHECK(tiny.code == 2);
  CHECK_THAT(tiny.output, Catch::Contains("expected a volume fraction in (0, 1]"));
  CHECK(!fs::exists(dir + "/tiny"));
}

TEST_CASE("cli: errors found after validation name the key and say what is wrong", "[cli]") {
  const std::string out = scratch("late_errors");
  const auto late = [&](const std::string& deck, const std::string& set) {
    const auto r = run_cli("run " + kSource + "/decks/" + deck + " --quiet --set \"" + set +
                           "\" --out " + out);
    CHECK(r.code == 2);
    CHECK_FALSE(fs::exists(out));
    return r.output;
  };
  CHECK_THAT(late("bar_pull.yaml", "boundary[0].thickness=1 nm"),
             Catch::Contains("boundary[0] (group 'clamp'): its region selects no element"));
  CHECK_THAT(late("bar_pull.yaml", "material.density=4.9e-324"),
             Catch::Contains("'auto' found no usable beam stiffness"));
  CHECK_THAT(late("bar_pull.yaml", "beam.young_modulus=4.9e-324"),
             Catch::Contains("check beam.young_modulus, beam.radius_ratio and material.density"));
  CHECK_THAT(late("bar_pull.yaml", "sample.file=" + kSource), Catch::Contains("(a directory: "));
  // An indenter that would jump over the contacts in one step (it tunnelled through the
  // sample with zero force and exit 0).
  CHECK_THAT(late("indentation_quick.yaml", "indenter.velocity=1e300"),
             Catch::Contains("more than 1 % of the smallest element radius"));
  // Grips that leave less than two element diameters between them (the deck refuses grips
  // that meet; this one leaves 1 um): the torsion run measured the grips' interface, exit 0.
  CHECK_THAT(late("torsion.yaml", "test.grip_thickness=19.5 um"),
             Catch::Contains("leave 1e-06 m between them, expected at least two mean element "
                             "diameters"));
  const auto r = run_cli("bogus " + kSource + "/decks/bar_pull.yaml");
  CHECK(r.code == 2);
  CHECK_THAT(r.output, Catch::Contains("unknown subcommand 'bogus'"));
}

TEST_CASE("cli: a failed write to standard output and a thread limit are reported", "[cli]") {
  const auto full =
      granosim::test::run_shell("( " + std::string(GRANOSIM_BINARY) + " schema > /dev/full ) ");
  CHECK(full.code == 2);
  CHECK_THAT(full.output, Catch::Contains("cannot write to standard output"));
  // A write that failed at an earlier flush (the run header is flushed before the time loop)
  // is reported too, and a failure's own exit code is kept: a time step 5 x the stability
  // limit blows up (exit 3).
  const std::string blown = scratch("full_blowup");
  const auto early = granosim::test::run_shell(
      "( " + std::string(GRANOSIM_BINARY) + " run " + kSource +
      "/decks/bar_pull.yaml --quiet --set 'integrator.time_step=2 ns' --set stop.max_steps=5000"
      " --set output.fields=false --out " +
      blown + " > /dev/full ) ");
  INFO(early.output);
  CHECK(early.code == 3);
  CHECK_THAT(early.output, Catch::Contains("numerical instability"));
  CHECK_THAT(early.output, Catch::Contains("cannot write to standard output"));
  // The threads a run gets, not the ones it asked for.
  const std::string out = scratch("thread_limit");
  const auto r = granosim::test::run_shell("OMP_THREAD_LIMIT=1 " + std::string(GRANOSIM_BINARY) +
                                           " run " + kSource +
                                           "/decks/bar_pull.yaml --quiet --threads 2 --set "
                                           "stop.max_steps=5 --set output.fields=false --out " +
                                           out);
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK_THAT(slurp(out + "/summary.yaml"), Catch::Contains("threads: 1\n"));
  // Without --threads, a batch job's OMP_NUM_THREADS (not every core of the node); --threads
  // wins over it.
  for (const auto& [env, args, expect] :
       {std::tuple<std::string, std::string, std::string>{"OMP_NUM_THREADS=3", "", "threads: 3\n"},
        {"OMP_NUM_THREADS=3", " --threads 1", "threads: 1\n"}}) {
    const auto e =
        granosim::test::run_shell(env + " " + std::string(GRANOSIM_BINARY) + " run " + kSource +
                                  "/decks/bar_pull.yaml --quiet --set "
                                  "stop.max_steps=5 --set output.fields=false --out " +
                                  out + args);
    INFO(env << args << "\n" << e.output);
    CHECK(e.code == 0);
    CHECK_THAT(slurp(out + "/summary.yaml"), Catch::Contains(expect));
  }
}

// The shell entry points parse their options before they install, build or mount anything:
// an unknown option is exit 2 with a message, --help exit 0.
TEST_CASE("cli: the shell entry points refuse unknown options", "[cli]") {
  for (const std::string name : {"test", "build", "setup", "check_fresh_machine"}) {
    const std::string script = kSource + "/scripts/" + name;
    const auto bad = granosim::test::run_shell(script + " --bogus");
    INFO(name << "\n" << bad.output);
    CHECK(bad.code == 2);
    CHECK_THAT(bad.output, Catch::Contains("--bogus"));
    CHECK(granosim::test::run_shell(script + " --help").code == 0);
  }
}

// The Python tools: bad arguments and inputs that are not what a script reads end with one
// line and exit code 2, never a traceback (scripts/lib/script_cli.py).
TEST_CASE("cli: the scripts refuse bad arguments and inputs without a traceback", "[cli]") {
  if (std::system("/usr/bin/python3 -c 'import h5py, numpy, yaml, matplotlib' 2>/dev/null") != 0) {
    WARN("python3 modules missing: script checks skipped");
    return;
  }
  const std::string dir = scratch("scripts_bad");
  fs::create_directories(dir);
  std::ofstream(dir + "/curves.csv") << "step,force_N\n1,abc\n";
  std::ofstream(dir + "/not_a_sample.h5") << "plain text\n";
  const std::string py = "/usr/bin/python3 " + kSource + "/scripts/";
  for (const std::string& cmd :
       {py + "validate_table1 --seeds ''",
        py + "convergence_failure --elements 0",
        py + "sweep_indentation --velocities a,b",
        py + "sweep_indentation --seeds 1,x",
        py + "sweep_indentation --time-steps 0",
        py + "plot_fabric --bins 0 x.csv",
        py + "sweep_indentation --deck " + dir + "/no_such_deck.yaml",
        py + "sweep_indentation --elements 0,none",
        py + "packing_profile " + dir + "/not_a_sample.h5",
        py + "packing_profile " + dir + "/not_a_sample.h5 --voxel 0.001",
        py + "plot_indentation " + dir,
        py + "validate_indentation --bin " + dir,
        py + "validate_indentation --deck " + dir + "/no_such_deck.yaml",
        py + "fuzz_decks --jobs 0",
        py + "fuzz_decks --keys '('",
        py + "fuzz_decks --decks " + dir + "/no_such_deck.yaml",
        py + "fuzz_decks --keys zzz_none",
        py + "validate_indentation --quick --deck " + kSource + "/decks/indentation_thick.yaml",
        py + "plot_indentation " + dir + "/no_such_run",
        py + "sweep_indentation --bin " + dir + "/no_such_binary",
        py + "study_failure_stability --rankine-thresholds 100",
        py + "stress_by_depth --strain -1",
        py + "convergence_elastic --seeds 0",
        py + "plot_fabric " + dir + "/curves.csv --out " + dir + "/no_such_folder/f.png"}) {
    const auto r = granosim::test::run_shell(cmd);
    INFO(cmd << "\n" << r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, !Catch::Contains("Traceback"));
  }
  // A damaged file is named in the message; the sweep's messages carry its own name.
  CHECK_THAT(granosim::test::run_shell(py + "plot_indentation " + dir).output,
             Catch::Contains(dir + "/curves.csv"));
  CHECK_THAT(granosim::test::run_shell(py + "sweep_indentation --bin " + dir + "/x").output,
             Catch::StartsWith("sweep_indentation:"));
  CHECK(!fs::exists(dir + "/contact_radius.png"));  // nothing drawn from a bad run
}

namespace {

// Runs tests/python/SCRIPT with /usr/bin/python3 when it has `modules` (a warning instead when
// it has not): the script exits 0, names no failed check and passed exactly `count` checks.
void run_python_checks(const std::string& modules, const std::string& script, int count) {
  if (std::system(("/usr/bin/python3 -c 'import " + modules + "' 2>/dev/null").c_str()) != 0) {
    WARN(modules << " not all available in /usr/bin/python3: " << script << " not run");
    return;
  }
  const auto r =
      granosim::test::run_shell("/usr/bin/python3 " + kSource + "/tests/python/" + script);
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK_THAT(r.output, !Catch::Contains("FAILED"));
  CHECK_THAT(r.output, Catch::Contains("checks passed: " + std::to_string(count)));
}

}  // namespace

// The measures the validation scripts report: the torsion crack's helix angle on points laid
// on known helices (with scattered, near-miss and grip-ring points beside them), the
// population standard deviation of Table 1, the least-squares fit, validate_indentation's
// units and validate_table1's damage onset on a hand-made run folder
// (tests/python/check_script_measures.py: one line per failed check).
TEST_CASE("cli: the validation scripts' helix angle and statistics match closed forms", "[cli]") {
  run_python_checks("numpy, yaml", "check_script_measures.py", 43);
}

// The figures the study scripts compute, on inputs whose answers are known by hand: the run
// cache of granosim_runs (a stand-in granosim), per-size means and sample standard deviations
// of convergence_elastic, the figure lines of convergence_failure, study_failure_stability,
// stress_by_depth and sweep_indentation with their runs stood in for, packing_profile on a
// sphere lattice and a cylinder, the fabric tensor of plot_fabric and plot_indentation's
// readers and crack-point selection (tests/python/check_script_figures.py).
TEST_CASE("cli: the study scripts' figures match closed forms", "[cli]") {
  run_python_checks("numpy, yaml, h5py, matplotlib", "check_script_figures.py", 140);
}

using granosim::test::kBarPullRegressionArgs;

// scripts/update_references makes each reference with its test's own arguments.
TEST_CASE("cli: update_references regenerates the references with the tests' arguments",
          "[cli][regression]") {
  const auto r = granosim::test::run_shell(kSource + "/scripts/update_references --dry-run");
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.output,
             Catch::Contains("/decks/bar_pull.yaml" + std::string(kBarPullRegressionArgs) +
                             " -> tests/reference/bar_pull.csv\n"));
  CHECK_THAT(r.output, Catch::Contains("/decks/indentation_quick.yaml" +
                                       std::string(granosim::test::kQuickRegressionArgs) +
                                       " -> tests/reference/indentation_quick.csv\n"));
}

TEST_CASE("cli: deck regression, bar_pull against reference curves", "[cli][regression]") {
  // Reference made by scripts/update_references. Tolerance per column: 1e-6 of the column's
  // largest magnitude, plus 1e-9 of the largest magnitude among columns of the same unit
  // (round-off noise in a column that is physically zero, e.g. a transverse displacement).
  // The run is deterministic; the tolerance absorbs compiler/libm/FMA differences only.
  const std::string out = scratch("regression_bar");
  auto r =
      run_cli("run " + kSource + "/decks/bar_pull.yaml" + kBarPullRegressionArgs + " --out " + out);
  REQUIRE(r.code == 0);
  std::vector<std::string> ref_cols, cols;
  auto ref = granosim::read_csv(kSource + "/tests/reference/bar_pull.csv", ref_cols);
  auto got = granosim::read_csv(out + "/curves.csv", cols);
  REQUIRE(cols == ref_cols);
  REQUIRE(got.size() == ref.size());
  auto unit = [](const std::string& c) { return c.substr(c.rfind('_') + 1); };
  std::vector<double> scale(cols.size(), 0.0);
  for (std::size_t c = 0; c < cols.size(); ++c)
    for (const auto& row : ref) scale[c] = std::max(scale[c], std::abs(row[c]));
  for (std::size_t c = 0; c < cols.size(); ++c) {
    double unit_scale = 0.0;
    for (std::size_t d = 0; d < cols.size(); ++d)
      if (unit(cols[d]) == unit(cols[c])) unit_scale = std::max(unit_scale, scale[d]);
    const double tol = 1e-6 * scale[c] + 1e-9 * unit_scale;
    for (std::size_t k = 0; k < ref.size(); ++k) {
      INFO(cols[c] << " row " << k << ": " << got[k][c] << " vs " << ref[k][c]);
      CHECK(std::abs(got[k][c] - ref[k][c]) <= tol);
    }
  }
}

TEST_CASE("cli: a saved sample gives the identical run as generation", "[cli][sample]") {
  const std::string deck = kSource + "/tests/decks/random_block.yaml";
  const std::string dir = scratch("sample_file");
  auto s = run_cli("sample " + deck + " --quiet --out " + dir);
  INFO(s.output);
  REQUIRE(s.code == 0);
  REQUIRE(fs::exists(dir + "/sample.h5"));
  CHECK(fs::exists(dir + "/beam_directions.csv"));
  // scripts/plot_fabric draws the directions (paper Fig. 3) and gives the fabric deviator of
  // the sample's report.
  const auto fab = granosim::test::run_shell(kSource + "/scripts/plot_fabric " + dir +
                                             "/beam_directions.csv --out " + dir + "/fabric.png");
  INFO(fab.output);
  CHECK(fab.code == 0);
  CHECK(fs::file_size(dir + "/fabric.png") > 10000);
  const std::string summary = slurp(dir + "/summary.yaml");
  const auto at = summary.find("fabric_deviator: ");
  const auto fig = fab.output.find("figure fabric_deviator = ");
  REQUIRE(at != std::string::npos);
  REQUIRE(fig != std::string::npos);
  CHECK(std::stod(fab.output.substr(fig + 25)) ==
        Approx(std::stod(summary.substr(at + 17))).margin(1e-5));
  CHECK_THAT(s.output, Catch::Contains("volume fraction"));
  CHECK_THAT(s.output, !Catch::Contains("sample: packing"));  // --quiet
  const std::string gen = scratch("sample_generated"), load = scratch("sample_loaded");
  auto a = run_cli("run " + deck + " --out " + gen);
  // Without --quiet, a random packing is announced before it is built (it can take minutes).
  CHECK_THAT(a.output, Catch::StartsWith("sample: packing "));
  CHECK_THAT(a.output, Catch::Contains(" at random, then Delaunay bonds ...\n"));
  auto b = run_cli("run " + deck + " --quiet --set sample.source=file --set sample.file=" + dir +
                   "/sample.h5 --out " + load);
  INFO(a.output << b.output);
  REQUIRE(a.code == 0);
  REQUIRE(b.code == 0);
  const std::string ca = slurp(gen + "/curves.csv");
  CHECK(ca.size() > 100);
  CHECK(ca == slurp(load + "/curves.csv"));
  // The built sample starts stress-free: at step 0 the elastic energy and the base reaction
  // are round-off (reference data recomputed from the stored positions), far below their
  // values 10 steps into the loading.
  std::vector<std::string> cols;
  auto rows = granosim::read_csv(gen + "/curves.csv", cols);
  REQUIRE(cols[3] == "elastic_energy_J");
  REQUIRE(cols[5] == "base_force_y_N");
  CHECK(rows[0][3] < 1e-15 * rows[1][3]);
  CHECK(std::abs(rows[0][5]) < 1e-9 * std::abs(rows.back()[5]));
  // The loaded sample's distributions are those of the generated one, and its provenance is
  // the file's: the seed that made it, not the deck's (changed here).
  for (const char* f :
       {"cardinal_histogram.csv", "radius_histogram.csv", "direction_histogram.csv"})
    CHECK(slurp(gen + "/" + f) == slurp(load + "/" + f));
  // So is its judgement against the packing's target (this small block misses the overlap
  // goal): the file's deck section gives the target.
  const auto criteria = [](const std::string& text) {
    const auto a = text.find("  criteria_met: ");
    return a == std::string::npos ? std::string("none") : text.substr(a, text.find('\n', a) - a);
  };
  CHECK(criteria(slurp(gen + "/summary.yaml")) == "  criteria_met: false");
  CHECK(criteria(slurp(load + "/summary.yaml")) == "  criteria_met: false");
  CHECK_THAT(b.output, Catch::Contains("sample misses a geometric criterion: mean overlap"));
  const std::string reseeded = scratch("sample_reseeded");
  auto c = run_cli("run --set sample.source=file --set sample.file=" + dir + "/sample.h5 " + deck +
                   " --quiet --set sample.seed=99 --set stop.max_steps=10 --set output.fields=true"
                   " --out " +
                   reseeded);
  INFO(c.output);  // also: a deck after a --set is the deck, not a second override
  REQUIRE(c.code == 0);
  const std::string seed = std::to_string(granosim::load_deck(deck).config.sample.seed);
  CHECK_THAT(slurp(reseeded + "/summary.yaml"), Catch::Contains("  seed: " + seed + "\n"));
  CHECK(std::system(("/usr/bin/python3 -c \"import h5py; assert int(h5py.File('" + reseeded +
                     "/fields.h5','r')['meta'].attrs['seed'])==" + seed + "\"")
                        .c_str()) == 0);
  // `granosim sample` into a run's folder leaves no output of that run beside its own.
  auto d = run_cli("sample " + deck + " --quiet --out " + gen);
  REQUIRE(d.code == 0);
  CHECK_FALSE(fs::exists(gen + "/curves.csv"));
  CHECK(fs::exists(gen + "/sample.h5"));
}

// scripts/packing_profile on a cube packing: the first layer against a flat face is looser
// than the interior (the reason small samples miss the overlap goal, README Model), and the
// layer's share of the volume is the geometric 1 − (1 − 2d/L)³.
TEST_CASE("cli: packing_profile finds the looser layer along the faces of a packing",
          "[cli][sample]") {
  if (std::system("/usr/bin/python3 -c 'import h5py, numpy' 2>/dev/null") != 0) {
    WARN("h5py or numpy not available in /usr/bin/python3: packing_profile check skipped");
    return;
  }
  const std::string dir = scratch("packing_profile");
  fs::create_directories(dir);
  const std::string deck = dir + "/cube.yaml";
  std::ofstream(deck) << "title: cube packing\n"
                         "sample:\n"
                         "  source: random\n"
                         "  shape: box\n"
                         "  size: [\"10 um\", \"10 um\", \"10 um\"]\n"
                         "  elements: 2000\n"
                         "  bonding: contacts\n"
                         "  seed: 3\n"
                         "beam:\n"
                         "  young_modulus: \"80 GPa\"\n"
                         "  radius_ratio: 0.7\n";
  const auto s = run_cli("sample " + deck + " --quiet --out " + dir + "/out");
  INFO(s.output);
  REQUIRE(s.code == 0);
  const auto run = granosim::test::run_shell("/usr/bin/python3 " + kSource +
                                             "/scripts/packing_profile " + dir + "/out/sample.h5");
  const std::string& out = run.output;
  INFO(out);
  REQUIRE(run.code == 0);
  const auto figure = [&](const std::string& name) {
    const std::string key = "figure " + name + " = ";
    const auto at = out.find(key);
    REQUIRE(at != std::string::npos);
    return std::stod(out.substr(at + key.size()));
  };
  const double face = figure("face_layer_fraction");
  const double interior = figure("interior_fraction");
  const double share = figure("face_layer_share");
  CHECK(face < interior - 0.04);  // measured: 0.56–0.58 against 0.65–0.68
  CHECK(interior > 0.62);
  // Mean diameter from the element count at φ = 0.63 in the 10 µm cube (radius uniform
  // ±25 %: ⟨r³⟩ = r̄³ (1 + 3·0.25²/3) = 1.0625 r̄³).
  const double d = 2.0 * std::cbrt(0.63 * 1e-15 / (2000 * 4.0 / 3.0 * std::numbers::pi * 1.0625));
  const double expected = 1.0 - std::pow(1.0 - 2.0 * d / 10e-6, 3);
  CHECK(share == Approx(expected).margin(0.01));
}

TEST_CASE("cli: a bad --threads value is refused with a clear message", "[cli]") {
  for (const char* bad : {"0", "-1", "1.5", "two", "1025", "2147483647"}) {
    const std::string out = scratch("bad_threads");
    const auto r = run_cli("run " + kSource + "/decks/bar_pull.yaml --quiet --out " + out +
                           " --threads " + bad);
    INFO(r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("--threads: expected a whole number of threads from 1 "
                                         "to 1024, found '" +
                                         std::string(bad) + "'"));
    CHECK_FALSE(fs::exists(out));
  }
}

TEST_CASE("cli: an empty --out is refused, not taken for the default folder", "[cli]") {
  for (const char* cmd : {"run", "sample", "calibrate"}) {
    const auto r =
        run_cli(std::string(cmd) + " " + kSource + "/decks/bar_pull.yaml --quiet --out ''");
    INFO(r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("--out: expected a directory path, found an empty value"));
  }
}

TEST_CASE("cli: a sample larger than this machine's memory is refused before it is built",
          "[cli][sample]") {
  // 1.5e8 elements (under the 2e8 cap) need at least 150 GB; a lattice spacing the same way.
  const struct {
    const char* deck;
    const char* set;
    const char* key;
  } cases[] = {
      {"packing_cube.yaml", "sample.elements=150000000",
       "sample.elements: 1.5e+08 elements need at least"},
      {"bar_pull.yaml", "sample.spacing=0.02 um", "sample.spacing: "},
  };
  for (const auto& c : cases) {
    const std::string out = scratch("too_big");
    // Under a time limit: were the refusal to break, the build would start (and exhaust the
    // memory); the limit ends it as a failure (exit 124) instead.
    const auto r = granosim::test::run_shell("timeout 120 " + std::string(GRANOSIM_BINARY) +
                                             " run " + kSource + "/decks/" + c.deck +
                                             " --quiet --set \"" + c.set + "\" --out " + out);
    INFO(r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains(c.key));
    CHECK_THAT(r.output,
               Catch::Contains("GB of memory (1 kB each at the least), this machine has"));
    CHECK_FALSE(fs::exists(out));
  }
}

// app/main.cpp: check prints the resolved deck and the deck's warnings; --threads takes 1024

// app/main.cpp: an allocation that fails (std::bad_alloc) is a clear error, exit code 2, and
// it comes before the output directory exists. The address space is limited to 400 MB, so a
// 3 000 000-element packing (which the memory check above lets through on this machine's
// physical memory) cannot be allocated.
TEST_CASE("cli: a sample that does not fit the address space limit is an out-of-memory error",
          "[cli][sample]") {
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer reserves terabytes of address space at start-up: no limit can be set.
  WARN("skipped under AddressSanitizer");
  SUCCEED();
#else
  for (const char* command : {"run", "sample"}) {
    const std::string out = scratch(std::string("oom_") + command);
    const auto r = granosim::test::run_shell(
        "ulimit -v 400000 && timeout 120 " + std::string(GRANOSIM_BINARY) + " " + command + " " +
        kSource + "/decks/packing_cube.yaml --quiet --set sample.elements=3000000 --out " + out);
    INFO(command << ": " << r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("granosim: error: out of memory: the input needs more "
                                         "memory than this process can have"));
    CHECK_FALSE(fs::exists(out));
  }
#endif
}
// (the top of its range).
TEST_CASE("cli: check prints the deck and its warnings, --threads takes 1024", "[cli]") {
  const std::string deck = kSource + "/decks/bar_pull.yaml";
  const auto check = run_cli("check " + deck + " --set stop.max_travel=1e-6");
  INFO(check.output);
  CHECK(check.code == 0);
  CHECK_THAT(check.output, Catch::Contains("beam:") && Catch::Contains("young_modulus:"));
  CHECK_THAT(check.output, Catch::Contains("granosim: warning: ") &&
                               Catch::Contains("stop.max_travel: has no effect"));
  const std::string out = scratch("threads_1024");
  const auto top = granosim::test::run_shell("OMP_THREAD_LIMIT=1 " + std::string(GRANOSIM_BINARY) +
                                             " run " + deck +
                                             " --quiet --threads 1024 --set stop.max_steps=5 "
                                             "--set output.fields=false --out " +
                                             out);
  INFO(top.output);
  CHECK(top.code == 0);
  CHECK_THAT(slurp(out + "/summary.yaml"), Catch::Contains("threads: 1\n"));
}

#include "io/runner.hpp"

#include <omp.h>
#include <signal.h>  // sigaction
#include <sys/resource.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>

#include "core/integrate/simulation.hpp"
#include "core/measure/indentation.hpp"
#include "core/measure/observers.hpp"
#include "core/model/failure.hpp"
#include "core/scene/assemble.hpp"
#include "core/scene/boundary.hpp"
#include "core/scene/mechanical_test.hpp"
#include "core/scene/scene.hpp"
#include "core/state/error.hpp"
#include "io/csv.hpp"
#include "io/fields.hpp"
#include "io/sample_file.hpp"
#include "io/summary.hpp"

namespace granosim {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

namespace fs = std::filesystem;

std::string default_out_dir(const std::string& deck_path) {
  return (fs::path("out") / fs::path(deck_path).stem()).string();
}

Sample obtain_sample(const SampleSpec& spec) {
  std::uint64_t seed = 0;
  return obtain_sample(spec, seed);
}

Sample obtain_sample(const SampleSpec& spec, std::uint64_t& seed, double* target_fraction) {
  seed = spec.seed;
  if (target_fraction)
    *target_fraction = spec.source == SampleSource::random ? spec.volume_fraction : kNaN;
  if (spec.source != SampleSource::file) return build_sample(spec);
  SampleFileInfo info;
  Sample s = load_sample(spec.file, info);
  seed = info.seed;
  // The resolved deck that made the file: a random packing's target, for its criteria.
  if (target_fraction) {
    try {
      const YAML::Node sample = YAML::Load(info.deck_section)["sample"];
      if (sample && sample["source"] && sample["source"].as<std::string>() == "random" &&
          sample["volume_fraction"])
        *target_fraction = sample["volume_fraction"].as<double>();
    } catch (const YAML::Exception&) {
      // Not a deck (a file written by other means): no target to judge the packing by.
    }
  }
  return s;
}

int default_threads() {
  // A batch system (or the user) that sets OMP_NUM_THREADS gives the cores of the job: use
  // them, not every core of the node. libgomp has read it into the default.
  if (const char* e = std::getenv("OMP_NUM_THREADS"); e != nullptr && *e != '\0')
    return omp_get_max_threads();
  return omp_get_num_procs();
}

namespace {

// A random packing of many elements takes a while (80 000: about 15 s, 320 000: about a
// minute on 2 cores) before anything else is printed: say so on stderr (not with --quiet).
Sample obtain_sample_timed(const SampleSpec& spec, bool quiet, double& seconds, std::uint64_t& seed,
                           double& target_fraction) {
  const bool announce = !quiet && spec.source == SampleSource::random;
  if (announce) {
    const std::string what =
        spec.elements > 0 ? std::to_string(spec.elements) + " elements"
                          : "elements of mean radius " + format_double(spec.mean_radius) + " m";
    std::fprintf(stderr, "sample: packing %s at random, then %s bonds ...\n", what.c_str(),
                 spec.bonding == BondingKind::delaunay   ? "Delaunay"
                 : spec.bonding == BondingKind::contacts ? "contact"
                                                         : "cutoff");
    std::fflush(stderr);
  }
  const auto t0 = std::chrono::steady_clock::now();
  Sample sample = obtain_sample(spec, seed, &target_fraction);
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sample;
}

// The thread count a parallel region will get (see runner.hpp), as reported in the run
// header and summary.yaml.
int set_threads(int requested) {
  const int n = requested > 0 ? requested : default_threads();
  omp_set_num_threads(n);
  return std::min(n, omp_get_thread_limit());
}

std::string out_dir_for(const RunOptions& opt, const std::string& deck_path) {
  return opt.out_dir.empty() ? default_out_dir(deck_path) : opt.out_dir;
}

// Peak resident memory of this process so far, MB.
double peak_memory_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

void make_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw UserError(dir + ": cannot create output directory: " + ec.message());
}

// The files a run writes, some only for some scenes (test.csv with a mechanical test, the
// failure logs with a criterion, fields with output.fields; the sample's distributions of
// write_distributions with every run), and beam_directions.csv of `granosim sample`, which a
// run does not write but whose beams need not be the run's. A rerun into the same directory
// (out/<deck name>/ by default) removes all of them first, so that no file of an earlier,
// different run is left beside this one's to be read as its result; so does `granosim
// sample`, which writes its own summary.yaml and distributions there. Other files (a
// sample.h5 a run may read, plots) are left alone. One of these names taken by a directory or
// a link is refused before anything is removed or written: the run would fail on it later,
// after the earlier outputs were gone. `also` names further files the command writes and
// replaces itself (`granosim sample`: sample.h5, its temporary sample.h5.tmp,
// beam_directions.csv), checked but not removed. The temporary names that summary.yaml and
// fields.xmf are written under before their rename are checked too, so that a directory
// there stops the command before the run instead of after it.
void clear_outputs(const std::string& dir, std::initializer_list<const char*> also = {}) {
  static constexpr const char* kOutputs[] = {"curves.csv", "summary.yaml", "fields.h5",
                                             "fields.xmf", "test.csv", "critical_elements.csv",
                                             "broken_beams.csv", "cardinal_histogram.csv",
                                             "radius_histogram.csv", "direction_histogram.csv",
                                             // granosim sample's: another sample's beams
                                             "beam_directions.csv",
                                             // written first, then renamed: a stale one is
                                             // removed, a directory there refused
                                             "summary.yaml.tmp", "fields.xmf.tmp"};
  std::vector<fs::path> paths;
  for (const char* name : kOutputs) paths.push_back(fs::path(dir) / name);
  for (const char* name : also) paths.push_back(fs::path(dir) / name);
  for (const fs::path& p : paths) {
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (ec || !fs::exists(st) || fs::is_regular_file(st)) continue;
    throw UserError(p.string() + ": exists and is not a regular file (" +
                    (fs::is_directory(st) ? "a directory"
                     : fs::is_symlink(st) ? "a link"
                                          : "special") +
                    "); the run writes this file: remove it or choose another --out");
  }
  for (const fs::path& p : paths) {
    if (std::find(also.begin(), also.end(), p.filename().string()) != also.end()) continue;
    std::error_code ec;
    if (fs::is_regular_file(fs::symlink_status(p, ec)) && !fs::remove(p, ec))
      throw UserError(p.string() + ": cannot remove the earlier run's output: " + ec.message());
  }
}

// SIGINT (Ctrl-C) and SIGTERM (kill, timeout, a batch system's time limit) during the time
// loop end the run at the next step with complete outputs up to it, instead of a curve cut
// anywhere, no summary and an HDF5 file left open. A second signal ends the process at once
// (SA_RESETHAND: the first one restores the default action).
std::atomic<bool> g_interrupt{false};
volatile std::sig_atomic_t g_signal = 0;
static_assert(std::atomic<bool>::is_always_lock_free);

void on_interrupt_signal(int sig) {
  g_signal = sig;
  g_interrupt.store(true, std::memory_order_relaxed);
}

class InterruptHandlers {
 public:
  InterruptHandlers() {
    g_interrupt.store(false);
    g_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_interrupt_signal;
    sa.sa_flags = SA_RESETHAND;
    sigemptyset(&sa.sa_mask);
    for (int k = 0; k < 2; ++k) {
      sigaction(kSignals[k], nullptr, &old_[k]);
      // A shell starts background jobs with SIGINT ignored: keep it so.
      if (old_[k].sa_handler != SIG_IGN) sigaction(kSignals[k], &sa, nullptr);
    }
  }
  ~InterruptHandlers() {
    for (int k = 0; k < 2; ++k) sigaction(kSignals[k], &old_[k], nullptr);
  }
  InterruptHandlers(const InterruptHandlers&) = delete;
  InterruptHandlers& operator=(const InterruptHandlers&) = delete;

 private:
  static constexpr int kSignals[2] = {SIGINT, SIGTERM};
  struct sigaction old_[2]{};
};

void report_to_summary(Summary& s, const std::string& prefix, const SampleReport& r) {
  s.set(prefix + ".elements", r.elements);
  s.set(prefix + ".beams", r.beams);
  s.set(prefix + ".volume_fraction", r.volume_fraction);
  s.set(prefix + ".cardinal_mean", r.cardinal_mean);
  s.set(prefix + ".cardinal_min", r.cardinal_min);
  s.set(prefix + ".cardinal_max", r.cardinal_max);
  s.set(prefix + ".cardinal_histogram", r.cardinal_histogram);  // [k]: elements with k beams
  s.set(prefix + ".fabric_deviator", r.fabric_deviator);
  s.set(prefix + ".fabric_tensor",
        std::vector<double>(r.fabric.data(), r.fabric.data() + 9));  // symmetric: any order
  s.set(prefix + ".direction_density_min", r.direction_density_min);
  s.set(prefix + ".direction_density_max", r.direction_density_max);
  s.set(prefix + ".radius_mean_m", r.radius_mean);
  s.set(prefix + ".radius_std_m", r.radius_std);
  s.set(prefix + ".radius_min_m", r.radius_min);
  s.set(prefix + ".radius_max_m", r.radius_max);
  s.set(prefix + ".radius_histogram", r.radius_histogram);  // equal bins, min to max
  s.set(prefix + ".mean_overlap_m", r.mean_overlap);
  s.set(prefix + ".max_overlap_m", r.max_overlap);
  s.set(prefix + ".dropped_edges", r.dropped_edges);
  s.set(prefix + ".surface_fraction", r.surface_fraction);
}

// The sample's distributions as CSV, beside the run's or the sample's other outputs (the
// issue's criteria report; scripts/plot_fabric draws them): cardinal_histogram.csv (beams,
// elements), radius_histogram.csv (radius_lo_m, radius_hi_m, elements) and
// direction_histogram.csv (ny_lo, ny_hi, azimuth_lo_deg, azimuth_hi_deg, beams, density; the
// bins of SampleReport::direction_histogram, density 1 for an isotropic sample).
void write_distributions(const std::string& dir, const SampleReport& r) {
  std::vector<std::vector<double>> rows;
  for (std::size_t k = 0; k < r.cardinal_histogram.size(); ++k)
    rows.push_back({static_cast<double>(k), static_cast<double>(r.cardinal_histogram[k])});
  write_csv_table((fs::path(dir) / "cardinal_histogram.csv").string(), {"beams", "elements"}, rows);
  rows.clear();
  const double bins = static_cast<double>(r.radius_histogram.size());
  for (std::size_t k = 0; k < r.radius_histogram.size(); ++k) {
    const double w = (r.radius_max - r.radius_min) / bins;
    rows.push_back({r.radius_min + w * static_cast<double>(k),
                    k + 1 == r.radius_histogram.size()
                        ? r.radius_max
                        : r.radius_min + w * static_cast<double>(k + 1),
                    static_cast<double>(r.radius_histogram[k])});
  }
  write_csv_table((fs::path(dir) / "radius_histogram.csv").string(),
                  {"radius_lo_m", "radius_hi_m", "elements"}, rows);
  rows.clear();
  const double expected = static_cast<double>(r.beams) / (kPolarBins * kAzimuthBins);
  for (int band = 0; band < kPolarBins; ++band)
    for (int sector = 0; sector < kAzimuthBins; ++sector) {
      const auto count = static_cast<double>(
          r.direction_histogram[static_cast<std::size_t>(band * kAzimuthBins + sector)]);
      rows.push_back(
          {static_cast<double>(band) / kPolarBins, static_cast<double>(band + 1) / kPolarBins,
           -180.0 + 360.0 * sector / kAzimuthBins, -180.0 + 360.0 * (sector + 1) / kAzimuthBins,
           count, expected > 0.0 ? count / expected : 0.0});
    }
  write_csv_table((fs::path(dir) / "direction_histogram.csv").string(),
                  {"ny_lo", "ny_hi", "azimuth_lo_deg", "azimuth_hi_deg", "beams", "density"}, rows);
}

// The geometric criteria of a random close packing (core/sample criteria_misses), generated
// or loaded from a file that says its target; lattices and lists have no packing target.
std::vector<std::string> sample_criteria_misses(double target_fraction, const SampleReport& r) {
  if (!std::isfinite(target_fraction)) return {};
  return criteria_misses(r, target_fraction);
}

void criteria_to_summary(Summary& s, const std::vector<std::string>& misses) {
  s.set("sample.criteria_met", misses.empty());
  std::string text;
  for (const auto& m : misses) text += (text.empty() ? "" : "; ") + m;
  if (!misses.empty()) s.set("sample.criteria_misses", text);
}

// A warning on stderr per criterion missed: the run goes on, but the sample is not one the
// calibrated parameters are known to transfer to (paper section 2.2).
void warn_criteria(const std::vector<std::string>& misses) {
  for (const auto& m : misses)
    std::cerr << "granosim: warning: sample misses a geometric criterion: " << m << "\n";
}

void print_report(std::ostream& os, const SampleReport& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "sample: %lld elements, %lld beams, volume fraction %.4f, cardinal %.2f "
                "[%lld..%lld], fabric deviator %.4f, mean radius %.4g m (std %.3g), "
                "mean overlap %.3g m, dropped edges %lld, surface fraction %.3f\n",
                static_cast<long long>(r.elements), static_cast<long long>(r.beams),
                r.volume_fraction, r.cardinal_mean, static_cast<long long>(r.cardinal_min),
                static_cast<long long>(r.cardinal_max), r.fabric_deviator, r.radius_mean,
                r.radius_std, r.mean_overlap, static_cast<long long>(r.dropped_edges),
                r.surface_fraction);
  os << buf;
  // The cardinal histogram as beams:elements, and the direction histogram's density range.
  os << "sample: cardinal histogram";
  for (std::size_t k = 0; k < r.cardinal_histogram.size(); ++k)
    if (r.cardinal_histogram[k] > 0) os << " " << k << ":" << r.cardinal_histogram[k];
  std::snprintf(buf, sizeof buf,
                "; beam direction density %.3f..%.3f of isotropic over %d bins of equal solid "
                "angle\n",
                r.direction_density_min, r.direction_density_max, kPolarBins * kAzimuthBins);
  os << buf;
}

// One progress line (percent, steps/s, ETA) on stderr; rewritten in place on a terminal,
// one line every 10 s otherwise (batch logs).
class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
  void update(const Simulation& sim, double frac, double sps) {
    if (quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    if (!tty_ && now - last_ < std::chrono::seconds(10)) return;
    last_ = now;
    const double remaining = frac > 0 ? (1.0 - frac) * static_cast<double>(sim.step) / frac : 0;
    // The fraction is that of the stop the stages can measure (the indenter's max_travel,
    // a test's max_strain, max_steps); ruin or failure usually ends the run before it, so
    // the time left is an upper bound.
    std::fprintf(stderr, "%s[%3.0f%%] step %lld, t = %.4g s, %.0f steps/s, ETA <= %.0f s%s",
                 tty_ ? "\r" : "", 100.0 * frac, static_cast<long long>(sim.step), sim.time, sps,
                 sps > 0 ? remaining / sps : 0.0, tty_ ? "   " : "\n");
    shown_ = true;
  }
  void done() {
    if (shown_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_, tty_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point last_{};
};

// The logs of a run that grow as it goes: the mechanical test's records (test.csv) and the
// failure events (critical_elements.csv, broken_beams.csv). Their new rows are written at
// every output step and at the end, so that a killed run keeps them up to its last curve
// row, as curves.csv (DESIGN.md 5).
class LogStreams {
 public:
  LogStreams(const Simulation& sim, const std::string& dir)
      : test_stage_(sim.find_stage<MechanicalTestStage>()),
        failure_stage_(sim.find_stage<FailureStage>()) {
    if (test_stage_) {
      // The load is a force in tension, a moment in bending and torsion.
      const std::string unit = sim.config.test.kind == TestKind::tensile ? "N" : "Nm";
      test_.emplace(
          (fs::path(dir) / "test.csv").string(),
          std::vector<std::string>{"step", "time_s", "strain", "load_" + unit, "imbalance_" + unit,
                                   "stress_Pa", "lateral_strain", "converged"});
    }
    if (failure_stage_) {
      critical_.emplace((fs::path(dir) / "critical_elements.csv").string(),
                        critical_element_columns());
      broken_.emplace((fs::path(dir) / "broken_beams.csv").string(), broken_beam_columns());
    }
  }

  // Writes the rows recorded since the last call.
  void sync() {
    if (test_stage_) {
      const auto& rec = test_stage_->records();
      for (; test_done_ < rec.size(); ++test_done_) {
        const TestRecord& r = rec[test_done_];
        test_->row({static_cast<double>(r.step), r.time, r.strain, r.load, r.imbalance, r.stress,
                    r.lateral_strain, r.converged ? 1.0 : 0.0},
                   false);
      }
      test_->flush();
    }
    if (failure_stage_) {
      const FailureLog& log = failure_stage_->log();
      for (; critical_done_ < log.critical.size(); ++critical_done_)
        critical_->row(critical_element_row(log.critical[critical_done_]), false);
      for (; broken_done_ < log.broken.size(); ++broken_done_)
        broken_->row(broken_beam_row(log.broken[broken_done_]), false);
      critical_->flush();
      broken_->flush();
    }
  }

  void close() {
    sync();
    for (auto* w : {&test_, &critical_, &broken_})
      if (*w) (*w)->close();
  }

 private:
  const MechanicalTestStage* test_stage_;
  const FailureStage* failure_stage_;
  std::optional<CsvWriter> test_, critical_, broken_;
  std::size_t test_done_ = 0, critical_done_ = 0, broken_done_ = 0;
};

// The mechanical test's results (summary.yaml, test.*; its records: LogStreams). After a
// numerical failure only the record count: moduli and strengths fitted to a blown-up state
// would be read as results.
void write_test(const MechanicalTestStage& test, Summary& summary, bool results) {
  summary.set("test.records", static_cast<std::int64_t>(test.records().size()));
  if (!results) return;
  const TestResult res = test.result();
  summary.set("test.unconverged_increments", res.unconverged);
  if (res.kind == TestKind::tensile) {
    summary.set("test.young_modulus_Pa", res.young_modulus);
    summary.set("test.poisson_ratio", res.poisson_ratio);
  } else {
    summary.set("test.modulus_Pa", res.modulus);
  }
  summary.set("test.peak_stress_Pa", res.peak_stress);
  summary.set("test.peak_strain", res.peak_strain);
  summary.set("test.failed", res.failed);
}

// Elements of boundary groups with breakable: false (failure never starts there).
std::int64_t unbreakable_count(const Simulation& sim) {
  return static_cast<std::int64_t>(
      std::count(sim.unbreakable.begin(), sim.unbreakable.end(), std::uint8_t{1}));
}

// Failure figures (summary failure.*; the events: LogStreams). Also called after a numerical
// failure.
void write_failure(const Simulation& sim, Summary& summary) {
  summary.set("failure.criterion", to_string(sim.config.failure.criterion));
  const auto* stage = sim.find_stage<FailureStage>();
  if (!stage) return;
  const FailureLog& log = stage->log();
  summary.set("failure.threshold_Pa", stage->threshold());
  summary.set("failure.unbreakable_elements", unbreakable_count(sim));
  summary.set("failure.critical_elements", static_cast<std::int64_t>(log.critical.size()));
  summary.set("failure.broken_beams", static_cast<std::int64_t>(log.broken.size()));
  summary.set("failure.first_break_step", log.first_break_step());
  summary.set("failure.first_break_time_s", log.first_break_time());
  std::int64_t by_mode[4] = {0, 0, 0, 0};
  for (const auto& e : log.broken) ++by_mode[static_cast<int>(e.mode)];
  for (int k = 1; k < 4; ++k)
    summary.set(std::string("failure.broken_by_mode.") + to_string(static_cast<BreakMode>(k)),
                by_mode[k]);
}

// The field file's failure events (with a criterion), then its closing.
void close_fields(FieldWriter* fields, const Simulation& sim) {
  if (!fields) return;
  if (const auto* stage = sim.find_stage<FailureStage>()) fields->write_events(stage->log());
  fields->close();
}

}  // namespace

int run_config(const RunConfig& config, const std::string& deck_path, const RunOptions& opt) {
  const int threads = set_threads(opt.threads);
  // Everything that can reject the input happens before the output directory exists.
  double build_s = 0.0;
  std::uint64_t seed = 0;
  double target_fraction = kNaN;
  Sample sample = obtain_sample_timed(config.sample, opt.quiet, build_s, seed, target_fraction);
  State st = assemble(sample, config.material, config.beam);
  Simulation sim(std::move(st.elements), std::move(st.beams), config);
  sim.threads = threads;
  setup_scene(sim, sample.shape);
  const std::vector<Column> columns = make_columns(config.output.curves, sim);

  const std::string dir = out_dir_for(opt, deck_path);
  make_dir(dir);
  clear_outputs(dir);
  std::vector<std::string> names;
  for (const auto& c : columns) names.push_back(c.name);
  write_distributions(dir, sample.report);
  CsvWriter curves((fs::path(dir) / "curves.csv").string(), names);
  LogStreams logs(sim, dir);
  std::unique_ptr<FieldWriter> fields;
  if (config.output.fields) fields = std::make_unique<FieldWriter>(dir, config.deck_text, seed);
  // The snapshots' stress field under any criterion: the stages then record their contact
  // loads (the indenter's, the supports' reactions), as for the hydrostatic criterion, and
  // the field writer forms that criterion's mean stress from them and the beam loads
  // (FieldWriter::write, mean_stresses). The force loop's virial sum is not needed for it.
  if (config.output.fields) sim.record_contact_loads = true;

  std::cout << "granosim " << GRANOSIM_VERSION << ": " << deck_path
            << (config.title.empty() ? "" : " (" + config.title + ")") << "\n";
  if (config.sample.source == SampleSource::file)
    std::cout << "sample: read from " << config.sample.file
              << " (shape, elements and beams come from the file; the deck's keys that "
                 "generate a sample are not used)\n";
  print_report(std::cout, sample.report);
  const std::vector<std::string> misses = sample_criteria_misses(target_fraction, sample.report);
  warn_criteria(misses);
  if (const auto* b = sim.find_stage<BoundaryStage>())
    for (const std::string& w : b->warnings()) std::cerr << "granosim: warning: " << w << "\n";
  std::printf(
      "time step %.4g s (%s; stability estimate sqrt(m/k) = %.4g s, ratio %.3f), "
      "%lld steps max, %d thread%s, output in %s\n",
      sim.dt, config.integrator.auto_time_step ? "auto" : "fixed", sim.dt_stable,
      sim.dt / sim.dt_stable, static_cast<long long>(config.stop.max_steps), threads,
      threads == 1 ? "" : "s", dir.c_str());
  if (const std::int64_t held = unbreakable_count(sim); held > 0 && sim.find_stage<FailureStage>())
    std::printf(
        "failure: %lld elements of boundary groups with breakable: false are never "
        "critical\n",
        static_cast<long long>(held));
  std::fflush(stdout);

  std::vector<double> row(columns.size());
  IndentationLog indentation_log;  // rows for the indentation figures (no-op without indenter)
  sim.on_output = [&](const Simulation& s) {
    for (std::size_t k = 0; k < columns.size(); ++k) row[k] = columns[k].value(s);
    curves.row(row);
    logs.sync();
    indentation_log.record(s);
  };
  if (fields) sim.on_snapshot = [&](const Simulation& s) { fields->write(s); };
  Progress progress(opt.quiet);
  sim.on_progress = [&](const Simulation& s, double f, double sps) { progress.update(s, f, sps); };

  Summary summary;
  summary.set("deck", deck_path);
  summary.set("title", config.title);
  report_to_summary(summary, "sample", sample.report);
  criteria_to_summary(summary, misses);
  summary.set("sample.seed", static_cast<std::int64_t>(seed));  // the file's, for a loaded one
  summary.set("sample.build_time_s", build_s);
  summary.set("run.time_step_s", sim.dt);
  summary.set("run.stability_estimate_s", sim.dt_stable);
  summary.set("run.threads", static_cast<std::int64_t>(threads));
  // How idle OpenMP threads waited (app/main.cpp chooses when the user did not): timings
  // depend on it.
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  const char* spins = std::getenv("GOMP_SPINCOUNT");
  summary.set("run.omp_wait_policy", std::string(policy ? policy : "unset"));
  summary.set("run.gomp_spincount", std::string(spins ? spins : "unset"));
  // What summary.yaml says of the time loop, after a normal end or a numerical failure.
  const auto loop_figures = [&](std::int64_t steps, double time, double wall, bool stable) {
    const double sps = wall > 0 ? static_cast<double>(steps) / wall : 0;
    summary.set("run.steps", steps);
    summary.set("run.simulated_time_s", time);
    summary.set("run.wall_time_s", wall);
    summary.set("run.steps_per_second", sps);
    summary.set("run.bond_steps_per_second", sps * static_cast<double>(sim.beams.size()));
    summary.set("run.broken_beams", broken_beam_count(sim));
    summary.set("run.critical_elements", critical_element_count(sim));
    write_failure(sim, summary);
    summary.set("run.peak_memory_MB", peak_memory_mb());
    if (const auto* test = sim.find_stage<MechanicalTestStage>())
      write_test(*test, summary, stable);
  };
  RunResult res;
  const auto loop_start = std::chrono::steady_clock::now();
  try {
    InterruptHandlers handlers;
    sim.interrupt = &g_interrupt;
    res = sim.run();
  } catch (const NumericalError& e) {
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
    progress.done();
    curves.close();
    try {
      logs.close();
    } catch (const NumericalError&) {
      // A record of the blown-up state (not finite): the logs end with the row before it.
    }
    close_fields(fields.get(), sim);
    summary.set("run.status", "numerical_failure");
    summary.set("run.message", std::string(e.what()));
    loop_figures(sim.step, sim.time, wall, false);
    summary.write((fs::path(dir) / "summary.yaml").string());
    std::cerr << "granosim: " << e.what() << "\n";
    if (!fields)
      std::cerr << "(no field snapshots: output.fields is off)\n";
    else if (sim.state_is_finite())
      std::cerr << "(last state written to " << dir << "/fields.h5)\n";
    else
      std::cerr << "(the state at step " << sim.step << " is not finite and is not written; the "
                << "last snapshot in " << dir << "/fields.h5 is the last one before the blow-up)\n";
    return 3;
  }
  progress.done();
  curves.close();
  logs.close();
  close_fields(fields.get(), sim);

  const double sps = res.wall_seconds > 0 ? static_cast<double>(res.steps) / res.wall_seconds : 0;
  const double bps = sps * static_cast<double>(sim.beams.size());
  const bool interrupted = res.stop_reason == "interrupted";
  const int signal_number = interrupted ? static_cast<int>(g_signal) : 0;
  summary.set("run.status", interrupted ? "interrupted" : "ok");
  summary.set("run.stop_reason", res.stop_reason);
  loop_figures(res.steps, res.time, res.wall_seconds, true);
  summary.set("run.kinetic_energy_J", sim.kinetic_energy());
  summary.set("run.elastic_energy_J", elastic_energy(sim));
  for (const IndentationFigure& f : indentation_figures(sim, indentation_log)) {
    if (f.integer)
      summary.set("indentation." + f.key, static_cast<std::int64_t>(f.value));
    else
      summary.set("indentation." + f.key, f.value);
  }
  summary.write((fs::path(dir) / "summary.yaml").string());
  std::printf("done: %lld steps (%s) in %.2f s wall, %.0f steps/s, %.3g bond-steps/s\n",
              static_cast<long long>(res.steps), res.stop_reason.c_str(), res.wall_seconds, sps,
              bps);
  if (interrupted) {
    std::fflush(stdout);
    std::cerr << "granosim: interrupted by signal " << signal_number << " ("
              << (signal_number == SIGINT ? "SIGINT" : "SIGTERM") << ") at step " << res.steps
              << "; the outputs in " << dir << " are complete up to that step\n";
    return 128 + signal_number;  // the shell's convention for a process ended by a signal
  }
  return 0;
}

int sample_config(const RunConfig& config, const std::string& deck_path, const RunOptions& opt) {
  set_threads(opt.threads);
  double build_s = 0.0;
  std::uint64_t seed = 0;
  double target_fraction = kNaN;
  Sample sample = obtain_sample_timed(config.sample, opt.quiet, build_s, seed, target_fraction);
  State st = assemble(sample, config.material, config.beam);
  const std::string dir = out_dir_for(opt, deck_path);
  make_dir(dir);
  // A run's outputs would not match the new sample.
  clear_outputs(dir, {"sample.h5", "sample.h5.tmp", "beam_directions.csv"});
  const std::string path = (fs::path(dir) / "sample.h5").string();
  save_sample(path, sample, st.beams.ref, st.elements.orientation, config.deck_text, seed);
  // Criteria as CSV: the distributions, and every beam's direction (for scripts/plot_fabric).
  write_distributions(dir, sample.report);
  std::vector<std::vector<double>> dirs;
  for (const Vec3& n : beam_directions(sample)) dirs.push_back({n.x(), n.y(), n.z()});
  write_csv_table((fs::path(dir) / "beam_directions.csv").string(), {"nx", "ny", "nz"}, dirs);
  Summary summary;
  summary.set("deck", deck_path);
  report_to_summary(summary, "sample", sample.report);
  const std::vector<std::string> misses = sample_criteria_misses(target_fraction, sample.report);
  criteria_to_summary(summary, misses);
  summary.set("sample.build_time_s", build_s);
  summary.write((fs::path(dir) / "summary.yaml").string());
  print_report(std::cout, sample.report);
  warn_criteria(misses);
  std::printf("built in %.2f s; saved %s\n", build_s, path.c_str());
  return 0;
}

}  // namespace granosim

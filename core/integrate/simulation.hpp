// The one time loop (STYLE.md "One time loop, with named stages"; DESIGN.md 3.3).
//
// Step order (velocity Verlet, world-frame angular velocity, isotropic spheres):
//   1. half kick      v += dt/2 · F/m, ω += dt/2 · T/I           (damped forces)
//   2. drift          x += dt · (v + (β−1) dt/2 · a), q ← exp(ω' dt/2) ⊗ q, renormalise
//   3. prescribe      stages impose kinematics (boundary groups, indenter position)
//   4. forces         beams (parallel, per beam) → gather per element in fixed order
//   5. add_forces     stages add external forces (group loads, indenter contact)
//   6. after_forces   stages evaluate failure criteria on this state
//   7. half kick      v += dt/2 · F/m, ω += dt/2 · T/I
//   8. constrain      stages fix velocity components
//   9. observe        output callback every curve_every steps; stability guard
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/model/beam_batch.hpp"
#include "core/model/beam_law.hpp"
#include "core/state/config.hpp"
#include "core/state/state.hpp"

namespace granosim {

class Simulation;

// A plug-in stage of the time loop. Scenes, boundary conditions, the indenter and the
// failure criteria are stages; the loop itself is written once, in Simulation::run.
class Stage {
 public:
  virtual ~Stage() = default;
  virtual std::string name() const = 0;
  // Called once by Simulation::add_stage: a stage may ask for optional loop outputs here.
  virtual void attached(Simulation&) {}
  virtual void prescribe(Simulation&) {}
  virtual void add_forces(Simulation&) {}
  virtual void after_forces(Simulation&) {}
  virtual void constrain(Simulation&) {}
  // ORs the degrees of freedom this stage holds into Simulation::fixed. A stage sets its
  // masks when it is built; Simulation::rebuild_fixed calls this on every attached stage when
  // one of them frees some (a released boundary group).
  virtual void hold(Simulation&) const {}
  // Return true to end the run; reason is reported in the summary.
  virtual bool wants_stop(const Simulation&, std::string& /*reason*/) { return false; }
  // How far this stage's own stop condition is (0..1, e.g. indenter travel / max travel),
  // or a negative value if it has none; the progress line shows the largest fraction.
  virtual double progress(const Simulation&) const { return -1.0; }
};

struct RunResult {
  std::int64_t steps = 0;
  double time = 0.0;  // s, simulated
  double wall_seconds = 0.0;
  std::string stop_reason;
};

class Simulation {
 public:
  Simulation(Elements elements, Beams beams, const RunConfig& config);

  // ---- state ----
  Elements el;
  Beams beams;
  Incidence incidence;
  BeamMaterial beam_material;
  RunConfig config;
  double dt = 0.0;         // s
  double dt_stable = 0.0;  // s, min √(m_min / k_axial) over beams (stability estimate)
  double time = 0.0;       // s
  std::int64_t step = 0;
  std::vector<Vec3> position0;  // m, positions at t = 0 (displacements, observers)
  double beam_energy = 0.0;     // J, elastic energy of intact beams at the last evaluation
  double external_work = 0.0;   // J, work of prescribed forces (bookkeeping for energy tests)
  int threads = 1;
  // Per-element fixed degrees of freedom: bits 0–2 translation x,y,z, bits 3–5 rotation.
  // A fixed component keeps its velocity at zero; kFixAll elements are moved only by stages.
  static constexpr std::uint8_t kFixAll = 0x3F;
  std::vector<std::uint8_t> fixed;
  // Failure bookkeeping (filled by the failure stage, DESIGN.md 3.4).
  std::vector<double> mean_stress;          // Pa, tr(σ_i)/3 per element (hydrostatic)
  std::vector<std::int64_t> critical_step;  // step at which element became critical, −1
  std::vector<std::int64_t> broken_step;    // per beam: step at which it broke, −1
  // Per element: 1 = failure never starts here (a boundary group with breakable: false):
  // never critical, and a beam with both ends marked never breaks by a beam criterion.
  std::vector<std::uint8_t> unbreakable;
  // Σ_j r_ij · f_ij over the intact beams of each element (N·m), summed by the force loop's
  // gather in incidence order when compute_virial is set (the hydrostatic criterion sets it;
  // the same operations and order as detail::virial_trace, so the same bits).
  bool compute_virial = false;
  std::vector<double> virial;
  // Loads that stages apply at a point of an element's surface rather than through a beam
  // (the indenter contact, the reaction of a support), for the element stress: σ_i gains
  // sym(arm ⊗ force) / Ω_i (Love–Weber; a beam's arm is r_ij / 2, hence eq. 2's 1/(2Ω)).
  // Cleared at the start of every force evaluation; stages append to it only when
  // records_contact_loads() (the hydrostatic criterion, or record_contact_loads for the
  // field snapshots' stress, with failure.contact_loads), in stage order, so the sums over it
  // are deterministic.
  struct ContactLoad {
    Index element;
    Vec3 arm;    // m, contact point − element centre
    Vec3 force;  // N, on the element
  };
  std::vector<ContactLoad> contact_loads;
  bool record_contact_loads = false;  // without the criterion's virial sum (io/runner)
  bool records_contact_loads() const {
    return (compute_virial || record_contact_loads) && config.failure.contact_loads;
  }

  // ---- stages ----
  std::vector<std::unique_ptr<Stage>> stages;
  Stage* add_stage(std::unique_ptr<Stage> s);
  // Clears the fixed-DOF masks and has every stage hold its own again.
  void rebuild_fixed();
  template <class T>
  T* find_stage() const {
    for (auto& s : stages)
      if (auto* p = dynamic_cast<T*>(s.get())) return p;
    return nullptr;
  }

  // ---- loop ----
  // Called every curve_every steps (and at step 0 and the last step).
  std::function<void(const Simulation&)> on_output;
  // Called every field_every steps (and at step 0 and the last step), and on a blow-up.
  std::function<void(const Simulation&)> on_snapshot;
  // Progress: called about once a second of wall time with the fraction done (0..1).
  std::function<void(const Simulation&, double fraction, double steps_per_second)> on_progress;
  // Set (by a signal handler, io/runner.cpp) to end the run at the next step, like a stop
  // condition: stop reason "interrupted", the last curve row and snapshot written.
  const std::atomic<bool>* interrupt = nullptr;

  // Evaluate all forces on the current state (stages 4–6); used at t = 0 and by tests.
  void compute_forces();
  // One full step (1–8) without observers or guard.
  void advance();
  // Run until the stop condition; throws NumericalError on a detected blow-up (after the
  // on_snapshot callback has written the last state).
  RunResult run();

  double kinetic_energy() const;  // J, translational + rotational
  // Throws NumericalError if a NaN/Inf or a speed above the guard threshold is found.
  void check_stability() const;
  // Every element's position, velocity, orientation, angular velocity and loads are finite.
  bool state_is_finite() const;
  double guard_speed() const { return guard_speed_; }

 private:
  void beam_forces();  // per-beam loads, then per-element gather
  void kick(double half_dt);
  void kick_drift(double half_dt);  // kick(half_dt), then the drift over dt
  void kick_one(std::size_t i, double h, bool local, double alpha);
  void drift_one(std::size_t i, double extra);
  HugeVector<ElementPose> pose_;   // per element, refreshed before the beam loop
  BeamBatch batch_;                // beam reference data packed for the vector force loop
  // Force loop schedule (DESIGN.md 3.3, "forces"): the beams are evaluated in chunks of
  // chunk_blocks_ blocks, handed out in increasing order to whichever thread is free, and each
  // element is gathered right after the chunk that holds its last beam, while those beam
  // loads are still in cache, once all its chunks are evaluated (those that wait for a chunk
  // of another thread are gathered after a later chunk or after the barrier). Sums are always
  // taken in incidence order, so the result does not depend on the thread count, on the chunk
  // size or on which thread evaluates what.
  //
  // Chunk size: about 8 chunks per thread (so that a thread slowed by other work on the
  // machine takes fewer of them), within [kMinChunkBlocks, kMaxChunkBlocks]. Small chunks are
  // costly: an element whose beams lie in chunks of both threads is gathered from load records
  // that the other core wrote, and those cross between the cores' caches. scripts/bench's deck
  // (500 steps) on 2 threads, medians of 5 alternating runs in two sets: 20.3 / 16.0 (set 1)
  // and 15.8 / 14.8 / 13.5 / 15.6 / 19.7 ns per bond-step (set 2) with chunks of 64 / 1024
  // and 512 / 1024 / 2048 / 4096 / 16384 blocks (the last: 4 chunks in all). Gathering each
  // element right after the 64-block slice of its last beam instead of after the whole chunk
  // (to keep the loads in cache) made no difference (15.2 against 15.2 ns).
  static constexpr std::size_t kMinChunkBlocks = 64;
  static constexpr std::size_t kMaxChunkBlocks = 2048;
  std::size_t chunk_blocks_ = kMinChunkBlocks;
  std::vector<std::size_t> chunk_offset_;  // CSR over chunks of the elements ready there
  std::vector<Index> chunk_element_;
  std::vector<std::uint32_t> first_chunk_;  // per element: chunk of its first beam
  std::vector<std::uint32_t> last_chunk_;  // per element: chunk of its last beam
  std::vector<std::vector<Index>>
      deferred_;                           // per thread: elements waiting for other threads' chunks
  std::vector<std::vector<Index>> ready_;  // per thread: gathered after the chunk
  HugeVector<double> beam_virial_;         // per beam d_b · force1 when compute_virial is set
  // Which chunks are evaluated in the current force loop: chunks are handed out in increasing
  // order (next), done[c] is set once chunk c is evaluated, and every chunk below mark is.
  struct ChunkClock {
    std::atomic<std::size_t> next{0};
    std::atomic<std::size_t> mark{0};
    std::vector<std::atomic<std::uint8_t>> done;
    void finish(std::size_t c);
    bool ready(std::size_t first, std::size_t last) const;
  };
  std::unique_ptr<ChunkClock> clock_;
  void build_gather_plan();
  void gather(std::size_t i);
  // gather() of kGatherGroup elements with their sums interleaved (bench_lattice, 2 threads:
  // 2 elements 8 % faster than 1, 4 another 3 %, 8 slower than 4).
  static constexpr int kGatherGroup = 4;
  void gather_group(const std::size_t* ids);
  void gather_list(const std::vector<Index>& list);
  template <bool Virial>
  void gather_loads(std::size_t i);
  template <bool Virial>
  void gather_interleaved(const std::size_t* ids);
  double guard_speed_ = 0.0;
};

// Time step estimate (DESIGN.md 3.3): min over intact beams of √(m_min / (EA/L0)).
double stable_time_step(const Elements& el, const Beams& beams, const BeamMaterial& mat);

}  // namespace granosim

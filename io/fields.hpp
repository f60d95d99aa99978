// HDF5 field snapshots with an XDMF sidecar (DESIGN.md 5), so ParaView opens them directly.
//
// DIR/fields.h5 layout:
//   /meta                  attributes deck (resolved deck text), version, seed
//   /connectivity/beams    M×2 int32 element indices (written once; connectivity never changes)
//   /connectivity/vertices N int32 0..N−1 (the XDMF Polyvertex topology)
//   /snapshots/000123      one group per snapshot (step zero-padded to at least 6 digits,
//                          link creation order tracked), attributes step (int64), time (s):
//     position N×3 (m), radius N (m), velocity N×3 (m/s), orientation N×4 (w x y z),
//     id N int64, mean_stress N (Pa, tr(σ_i)/3 of paper eq. 2, with any criterion),
//     critical N uint8,
//     critical_step N int64 (−1: never), beams M×2 int32 (hard link to /connectivity/beams),
//     intact M uint8, broken_step M int64 (−1: never)
//   /events/critical       the failure log's critical elements, in order (write_events):
//                          step N int64, time N (s), element N int64 (id), position N×3 (m),
//                          mean_stress N (Pa)
//   /events/broken         its broken beams: step M int64, time M (s), beam M int64,
//                          elements M×2 int64 (ids), midpoint M×3 (m), criterion M uint8
//                          (1 hydrostatic, 2 rankine), mode M uint8 (1 axial, 2 bending,
//                          3 torsion), stress M (Pa); the same as the two event CSVs
// DIR/fields.xmf (XDMF 3) is rewritten after each snapshot: a temporal collection whose
// items are spatial collections of an "elements" grid (Polyvertex) and a "beams" grid
// (Polyline, 2 nodes per cell, over the same positions).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/integrate/simulation.hpp"
#include "core/model/failure.hpp"
#include "core/state/state.hpp"

namespace granosim {

class FieldWriter {
 public:
  // Creates DIR (if needed) and DIR/fields.h5 (truncated). UserError if it cannot.
  FieldWriter(const std::string& dir, const std::string& deck_text, std::uint64_t seed);
  FieldWriter(const std::string& dir, const Simulation& sim)
      : FieldWriter(dir, sim.config.deck_text, sim.config.sample.seed) {}
  ~FieldWriter();  // closes without throwing
  FieldWriter(const FieldWriter&) = delete;
  FieldWriter& operator=(const FieldWriter&) = delete;
  FieldWriter(FieldWriter&&) noexcept;
  FieldWriter& operator=(FieldWriter&&) noexcept;

  // One snapshot. mean_stress and critical_step may be empty (zeros / −1 are written),
  // broken_step may be empty (−1). Element and beam counts and the beam connectivity must
  // stay those of the first snapshot (InternalError otherwise). A second call with the step
  // of the last snapshot is ignored (same state, e.g. the final step of a run that is also
  // a field_every step). The file is flushed and fields.xmf rewritten before returning.
  // HDF5 failures: UserError "DIR/fields.h5: cannot write ...".
  void write(std::int64_t step, double time, const Elements& el, const Beams& beams,
             const std::vector<double>& mean_stress, const std::vector<std::int64_t>& critical_step,
             const std::vector<std::int64_t>& broken_step);
  // The snapshot of sim's state. The hydrostatic criterion forms the mean stress of every
  // element each step (sim.mean_stress); under another criterion, or none, it is formed here
  // from the step's beam loads and recorded contact loads with the same sums (mean_stresses,
  // failure.volume), so that every run's snapshots carry the stress field. The contact loads
  // are recorded when sim.records_contact_loads() (the runner sets record_contact_loads when
  // fields are written).
  void write(const Simulation& sim);
  // The run's failure events (/events; once, at the end of a run with a criterion).
  void write_events(const FailureLog& log);
  void close();  // flush and close the file; later writes are an InternalError

  const std::string& h5_path() const;
  const std::string& xmf_path() const;
  std::size_t snapshots() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// "%06lld": the snapshot group name of a step.
std::string snapshot_name(std::int64_t step);

}  // namespace granosim

// The work behind the CLI verbs: build the sample, run the scene, write the outputs.
// app/main.cpp only parses the command line and maps exceptions to exit codes.
#pragma once

#include <string>

#include "core/sample/sample.hpp"
#include "core/state/config.hpp"

namespace granosim {

struct RunOptions {
  std::string out_dir;  // empty: out/<deck file stem>
  int threads = 0;      // 0: default_threads()
  bool quiet = false;   // no progress line
};

// Threads when --threads is not given: OMP_NUM_THREADS if it is set (a batch job's cores),
// else every core this process may run on; within OMP_THREAD_LIMIT either way.
int default_threads();

// The sample a deck describes: loaded from sample.file or generated (then sorted and
// reported). Throws UserError for impossible geometry.
Sample obtain_sample(const SampleSpec& spec);
// The same, with the seed that made the sample: the deck's for a generated one, the one the
// file records for a loaded one; and, given target_fraction, the volume fraction the random
// packing aimed at (the deck's, or the one in a file's deck_section; NaN for a lattice, a
// list, or a file that does not say).
Sample obtain_sample(const SampleSpec& spec, std::uint64_t& seed,
                     double* target_fraction = nullptr);

// `granosim run`: returns the exit code (0, or 3 on a detected instability; the message is
// printed). Bad input throws UserError before any file is created.
int run_config(const RunConfig& config, const std::string& deck_path, const RunOptions& opt);

// `granosim sample`: build the sample and save it (HDF5 + criteria CSV) into the out dir.
int sample_config(const RunConfig& config, const std::string& deck_path, const RunOptions& opt);

// Default output directory for a deck: out/<stem>.
std::string default_out_dir(const std::string& deck_path);

}  // namespace granosim

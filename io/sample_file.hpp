// Sample files (DESIGN.md 3.1): a built sample saved to HDF5 so that a deck can load it
// instead of generating one and get the identical run.
//
// Layout (all doubles native IEEE 754 binary64, so a round trip is bit-exact):
//   /                  attributes format = "granosim-sample", format_version = 1, version,
//                      seed (uint64), deck_section (the deck's sample section that made it)
//   /position N×3 (m), /radius N (m), /orientation N×4 (w x y z), /bonds B×2 int32
//   /beam_ref/         length0 B (m), radius B (m), dir1, dir2, perp1, perp2 B×3
//   /shape             attributes kind ("box" | "cylinder"), size [3] (m), radius (m), length (m)
//   /report            attributes for the scalar SampleReport fields;
//                      datasets cardinal_histogram K int64, fabric 3×3 (row-major)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/sample/sample.hpp"
#include "core/state/state.hpp"

namespace granosim {

// What made the sample (not part of Sample itself).
struct SampleFileInfo {
  std::string deck_section;
  std::uint64_t seed = 0;
  std::string version;  // granosim version that wrote the file
};

// Save s with the beams' reference data (refs[k] belongs to s.bonds[k]) and the element
// orientations (empty: identity). Written to "PATH.tmp" and renamed, so an interrupted save
// leaves no half-written PATH. UserError "PATH: cannot write ..." on failure; sizes that do
// not match s are an InternalError.
void save_sample(const std::string& path, const Sample& s, const std::vector<BeamRef>& refs,
                 const std::vector<Quat>& orientation, const std::string& deck_section,
                 std::uint64_t seed);

// Load a sample file: position, radius, bonds, report, shape, orientation and beam_refs
// filled. UserError naming the path and what is wrong (missing, not HDF5, missing dataset
// or attribute, wrong shape or type, bond index out of range).
Sample load_sample(const std::string& path);
Sample load_sample(const std::string& path, SampleFileInfo& info);

}  // namespace granosim

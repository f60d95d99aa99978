// Small helpers shared by the tests: hand-made samples and configs.
#pragma once

#include <array>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/integrate/simulation.hpp"
#include "core/sample/sample.hpp"
#include "core/scene/assemble.hpp"

namespace granosim::test {

// A whole file's bytes ("" when it cannot be read).
inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The paper's target numbers: ../shared/reference/andre2013.yaml beside the checkout where
// the project's shared folder is present, else the copy committed in tests/reference (kept
// identical by a test in test_tensile.cpp), so that a lone clone runs the suite too.
inline std::string shared_reference(const std::string& source_dir) {
  return source_dir + "/../shared/reference/andre2013.yaml";
}
inline std::string reference_yaml(const std::string& source_dir) {
  const std::string shared = shared_reference(source_dir);
  return std::filesystem::exists(shared) ? shared
                                         : source_dir + "/tests/reference/andre2013.yaml";
}

inline RunConfig basic_config(double beam_modulus = 100e9, double radius_ratio = 0.5) {
  RunConfig c;
  c.material.density = 2200.0;
  c.beam.young_modulus = beam_modulus;
  c.beam.poisson_ratio = 0.3;
  c.beam.radius_ratio = radius_ratio;
  c.stop.max_steps = 100;
  return c;
}

// A sample from explicit lists; volume fraction 1 so element density = material density.
inline Sample list_sample(const std::vector<Vec3>& pos, const std::vector<double>& radius,
                          const std::vector<std::array<Index, 2>>& bonds) {
  Sample s;
  s.position = pos;
  s.radius = radius;
  s.bonds = bonds;
  s.report.volume_fraction = 1.0;
  return s;
}

// A boundary group on a face of the sample's bounding box (axis 0 x, 1 y, 2 z; side −1 the
// lower face, +1 the upper), holding the translation components flagged in `fix`.
inline GroupSpec face_group(const std::string& name, int axis, int side, double thickness,
                            std::array<bool, 3> fix) {
  GroupSpec g;
  g.name = name;
  g.region.kind = RegionKind::face;
  g.region.face_axis = axis;
  g.region.face_side = side;
  g.region.thickness = thickness;
  g.fix_translation = fix;
  return g;
}

inline Simulation make_sim(const Sample& s, const RunConfig& c) {
  State st = assemble(s, c.material, c.beam);
  return Simulation(std::move(st.elements), std::move(st.beams), c);
}

// Simple cubic lattice n×n×n of spacing a, bonded to nearest neighbours.
inline Sample cubic_sample(int n, double a) {
  Sample s;
  auto idx = [n](int i, int j, int k) { return static_cast<Index>((i * n + j) * n + k); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        s.position.emplace_back(a * i, a * j, a * k);
        s.radius.push_back(0.5 * a);
      }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        if (i + 1 < n) s.bonds.push_back({idx(i, j, k), idx(i + 1, j, k)});
        if (j + 1 < n) s.bonds.push_back({idx(i, j, k), idx(i, j + 1, k)});
        if (k + 1 < n) s.bonds.push_back({idx(i, j, k), idx(i, j, k + 1)});
      }
  s.report.volume_fraction = 1.0;
  return s;
}

}  // namespace granosim::test

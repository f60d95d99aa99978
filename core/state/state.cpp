#include "core/state/state.hpp"

#include <cmath>

#include "core/state/error.hpp"

namespace granosim {

void Elements::resize(std::size_t n) {
  position.resize(n, Vec3::Zero());
  velocity.resize(n, Vec3::Zero());
  orientation.resize(n, Quat::Identity());
  angular_velocity.resize(n, Vec3::Zero());
  force.resize(n, Vec3::Zero());
  torque.resize(n, Vec3::Zero());
  radius.resize(n, 0.0);
  mass.resize(n, 0.0);
  inertia.resize(n, 0.0);
  id.resize(n, 0);
}

std::size_t Beams::intact_count() const {
  std::size_t n = 0;
  for (auto f : intact) n += f;
  return n;
}

void Beams::resize(std::size_t n) {
  first.resize(n, 0);
  second.resize(n, 0);
  ref.resize(n);
  intact.resize(n, 1);
  load.resize(n, BeamEndLoads::zero());
}

Incidence Incidence::build(std::size_t n_elements, const Beams& beams) {
  Incidence inc;
  inc.offset.assign(n_elements + 1, 0);
  for (std::size_t b = 0; b < beams.size(); ++b) {
    ++inc.offset[static_cast<std::size_t>(beams.first[b]) + 1];
    ++inc.offset[static_cast<std::size_t>(beams.second[b]) + 1];
  }
  for (std::size_t i = 0; i < n_elements; ++i) inc.offset[i + 1] += inc.offset[i];
  inc.beam.resize(inc.offset.back());
  inc.side.resize(inc.offset.back());
  std::vector<std::size_t> fill(inc.offset.begin(), inc.offset.end() - 1);
  // Beams visited in increasing index: each element's list is sorted by beam index.
  for (std::size_t b = 0; b < beams.size(); ++b) {
    const auto i = static_cast<std::size_t>(beams.first[b]);
    const auto j = static_cast<std::size_t>(beams.second[b]);
    inc.beam[fill[i]] = static_cast<Index>(b);
    inc.side[fill[i]++] = 0;
    inc.beam[fill[j]] = static_cast<Index>(b);
    inc.side[fill[j]++] = 1;
  }
  return inc;
}

BeamRef make_beam_ref(const Elements& el, Index a, Index b, double radius_ratio) {
  const auto ia = static_cast<std::size_t>(a);
  const auto ib = static_cast<std::size_t>(b);
  const Vec3 d = el.position[ib] - el.position[ia];
  const double L = d.norm();
  GRANOSIM_CHECK(L > 0.0, "beam between coincident elements");
  const Vec3 n0 = d / L;
  // Deterministic perpendicular: cross with the world axis least aligned with n0.
  Eigen::Index k = 0;
  n0.cwiseAbs().minCoeff(&k);
  const Vec3 axis = Vec3::Unit(k);
  const Vec3 t0 = n0.cross(axis).normalized();
  const Mat3 Ra = el.orientation[ia].toRotationMatrix();
  const Mat3 Rb = el.orientation[ib].toRotationMatrix();
  BeamRef r;
  r.length0 = L;
  r.radius = radius_ratio * 0.5 * (el.radius[ia] + el.radius[ib]);
  r.dir1 = Ra.transpose() * n0;
  r.dir2 = Rb.transpose() * n0;
  r.perp1 = Ra.transpose() * t0;
  r.perp2 = Rb.transpose() * t0;
  return r;
}

}  // namespace granosim

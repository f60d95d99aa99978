#include "core/model/beam_batch.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include "core/state/error.hpp"

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace granosim {

namespace {

constexpr int W = BeamBatch::kLanes;

// Same series as detail::atan_ratio_series (atan(t)/t), written out for the vector loop.
inline double atan_ratio(double t2) {
  constexpr double c3 = 1.0 / 3.0, c5 = 1.0 / 5.0, c7 = 1.0 / 7.0, c9 = 1.0 / 9.0;
  return 1.0 - t2 * (c3 - t2 * (c5 - t2 * (c7 - t2 * c9)));
}

constexpr int kPoseSize = static_cast<int>(sizeof(ElementPose) / sizeof(double));
static_assert(kPoseSize == 8 && W % 4 == 0);

#if defined(__AVX512F__)
// The shuffles with an all-ones mask: GCC 12's unmasked intrinsics pass _mm512_undefined_pd()
// and trip -Wuninitialized (a false positive); the instructions are the same.
inline __m512d unpacklo(__m512d a, __m512d b) { return _mm512_mask_unpacklo_pd(a, 0xff, a, b); }
inline __m512d unpackhi(__m512d a, __m512d b) { return _mm512_mask_unpackhi_pd(a, 0xff, a, b); }
template <int Imm>
inline __m512d shuffle128(__m512d a, __m512d b) {
  return _mm512_mask_shuffle_f64x2(a, 0xff, a, b, Imm);
}

// 8 × 8 transpose in registers: rows r[l] in, columns r[c] out (three shuffle stages).
inline void transpose8(__m512d (&r)[8]) {
  __m512d t[8], u[8];
  for (int k = 0; k < 8; k += 2) {
    t[k] = unpacklo(r[k], r[k + 1]);      // columns 0, 2, 4, 6 of rows k, k + 1
    t[k + 1] = unpackhi(r[k], r[k + 1]);  // columns 1, 3, 5, 7
  }
  for (int h = 0; h < 2; ++h) {                       // h = 0: even columns, 1: odd columns
    u[4 * h + 0] = shuffle128<0x88>(t[h], t[h + 2]);  // 128-bit lanes 0, 2
    u[4 * h + 1] = shuffle128<0xdd>(t[h], t[h + 2]);  // lanes 1, 3
    u[4 * h + 2] = shuffle128<0x88>(t[h + 4], t[h + 6]);
    u[4 * h + 3] = shuffle128<0xdd>(t[h + 4], t[h + 6]);
    r[h + 0] = shuffle128<0x88>(u[4 * h + 0], u[4 * h + 2]);  // column h
    r[h + 4] = shuffle128<0xdd>(u[4 * h + 0], u[4 * h + 2]);  // column h + 4
    r[h + 2] = shuffle128<0x88>(u[4 * h + 1], u[4 * h + 3]);  // column h + 2
    r[h + 6] = shuffle128<0xdd>(u[4 * h + 1], u[4 * h + 3]);  // column h + 6
  }
}
#endif

// out[k][l] = pose[idx[l]][k]: the poses of W elements in lane order.
inline void transpose_poses(const double* __restrict pose, const Index* idx,
                            double (*__restrict out)[W]) {
#if defined(__AVX512F__)
  // A pose is one vector of 8 doubles: 8 rows in, 8 full-width columns out (stored whole,
  // so that the vector loop's loads of them are forwarded from single stores).
  static_assert(W == 8 && kPoseSize == 8);
  __m512d r[8];
  for (int l = 0; l < W; ++l) r[l] = _mm512_load_pd(pose + kPoseSize * idx[l]);
  transpose8(r);
  for (int c = 0; c < kPoseSize; ++c) _mm512_store_pd(out[c], r[c]);
#elif defined(__AVX2__)
  // 4 × 4 blocks: 4 elements' rows of 4 doubles in, 4 columns out (unpack + lane permute).
  for (int l = 0; l < W; l += 4) {
    const double* p0 = pose + kPoseSize * idx[l];
    const double* p1 = pose + kPoseSize * idx[l + 1];
    const double* p2 = pose + kPoseSize * idx[l + 2];
    const double* p3 = pose + kPoseSize * idx[l + 3];
    for (int c = 0; c < kPoseSize; c += 4) {
      const __m256d r0 = _mm256_loadu_pd(p0 + c), r1 = _mm256_loadu_pd(p1 + c);
      const __m256d r2 = _mm256_loadu_pd(p2 + c), r3 = _mm256_loadu_pd(p3 + c);
      const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
      const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
      _mm256_store_pd(&out[c][l], _mm256_permute2f128_pd(t0, t2, 0x20));
      _mm256_store_pd(&out[c + 1][l], _mm256_permute2f128_pd(t1, t3, 0x20));
      _mm256_store_pd(&out[c + 2][l], _mm256_permute2f128_pd(t0, t2, 0x31));
      _mm256_store_pd(&out[c + 3][l], _mm256_permute2f128_pd(t1, t3, 0x31));
    }
  }
#else
  for (int l = 0; l < W; ++l)
    for (int k = 0; k < kPoseSize; ++k) out[k][l] = pose[kPoseSize * idx[l] + k];
#endif
}

// The lanes' loads o[k][l] (k: the 9 doubles of BeamEndLoads) to the records out[9 l + k].
inline void store_loads(const double (*__restrict o)[W], double* __restrict out) {
#if defined(__AVX512F__)
  // Components 0–7 transposed in registers, each record's first 8 doubles stored at once.
  __m512d r[8];
  for (int k = 0; k < 8; ++k) r[k] = _mm512_load_pd(o[k]);
  transpose8(r);
  for (int l = 0; l < W; ++l) {
    _mm512_storeu_pd(out + 9 * l, r[l]);
    out[9 * l + 8] = o[8][l];
  }
#else
  for (int l = 0; l < W; ++l)
    for (int k = 0; k < 9; ++k) out[9 * l + k] = o[k][l];
#endif
}

// The rotation matrix (row-major) of the unit quaternion (w, x, y, z) in pose components
// 3–6 of lane l, as Eigen's toRotationMatrix() forms it.
struct Rot {
  double m[9];
};
[[gnu::always_inline]] inline Rot rotation_of(const double (*P)[W], int l) {
  const double w = P[3][l], x = P[4][l], y = P[5][l], z = P[6][l];
  const double tx = 2.0 * x, ty = 2.0 * y, tz = 2.0 * z;
  const double twx = tx * w, twy = ty * w, twz = tz * w;
  const double txx = tx * x, txy = ty * x, txz = tz * x;
  const double tyy = ty * y, tyz = tz * y, tzz = tz * z;
  return {{1.0 - (tyy + tzz), txy - twz, txz + twy, txy + twz, 1.0 - (txx + tzz), tyz - twx,
           txz - twy, tyz + twx, 1.0 - (txx + tyy)}};
}

// o = R v.
[[gnu::always_inline]] inline void rotate(const Rot& R, double vx, double vy, double vz, double& ox,
                                          double& oy, double& oz) {
  ox = R.m[0] * vx + R.m[1] * vy + R.m[2] * vz;
  oy = R.m[3] * vx + R.m[4] * vy + R.m[5] * vz;
  oz = R.m[6] * vx + R.m[7] * vy + R.m[8] * vz;
}

// Prefetch distances of the force loop, in blocks. The poses of the second ends of a block's
// beams are scattered over the element array, beyond the reach of the hardware prefetcher;
// the blocks themselves are read in order, but 13 cache lines a block came too fast for it on
// this project's machine: with the blocks asked for 4 ahead and the poses 2 ahead (1 before),
// scripts/bench's deck (500 steps) went from 35.8 to 21.8 ns per bond-step on 1 thread and
// from 24.5 to 19.8 on 2 (medians of 5 alternating runs; blocks 2, 8 and 16 ahead, or poses
// 1 ahead, gave the same within the machine's noise).
constexpr std::size_t kPoseAhead = 2;
constexpr std::size_t kBlockAhead = 4;

// Ask for a later block's poses while this one is computed.
inline void prefetch_poses(const double* pose, const BeamBatch::Block& bk) {
  for (int l = 0; l < W; ++l) {
    const double* a = pose + kPoseSize * bk.first[l];
    const double* b = pose + kPoseSize * bk.second[l];
    __builtin_prefetch(a);
    __builtin_prefetch(b);
  }
}

// Ask for a later block's reference data (every cache line of it).
inline void prefetch_block(const BeamBatch::Block& bk) {
  const char* p = reinterpret_cast<const char*>(&bk);
  for (std::size_t c = 0; c < sizeof(BeamBatch::Block); c += 64) __builtin_prefetch(p + c);
}

// d_b · force1 of a beam (the virial term of its two ends, d_b = x_second − x_first), with
// the operations of Eigen's d.dot(f) as GCC compiles it elsewhere (detail::virial_trace; the
// gather formed this term that way before it moved here): d_x f_x + d_y f_y with both products
// rounded, then the z term fused when the machine has FMA, fma(d_z, f_z, ·). Contraction is
// off here so that the compiler fuses nothing else; the vector and the scalar path give the
// same bits. tests/test_integrator.cpp checks the element sums against virial_trace.
#pragma GCC push_options
#pragma GCC optimize("fp-contract=off")
[[gnu::always_inline]] inline double dot_as_eigen(double dx, double dy, double dz, double fx,
                                                  double fy, double fz) {
#if defined(__FMA__)
  return std::fma(dz, fz, dx * fx + dy * fy);
#else
  return dz * fz + (dx * fx + dy * fy);
#endif
}
[[gnu::noinline]] void virial_terms(const double (*__restrict d)[W],
                                    const double (*__restrict f)[W], double* __restrict out) {
  for (int l = 0; l < W; ++l)
    out[l] = dot_as_eigen(d[0][l], d[1][l], d[2][l], f[0][l], f[1][l], f[2][l]);
}
#pragma GCC pop_options

// One block of W beams: lanes computed with the small-angle series; exact[l] = 1 where the
// lane must be recomputed by beam_loads() (angle beyond the series range).
template <bool WithVirial>
[[gnu::noinline]] void evaluate_block(const double* __restrict pose, const BeamBatch::Block& bk,
                                      const std::uint8_t* __restrict live, double* __restrict out,
                                      double* __restrict vout, std::int64_t* __restrict exact) {
  // The flags as 64-bit lanes, the width of the doubles: narrower lanes would make the
  // compiler pick a vector length above W for the whole loop and give up.
  std::int64_t on_[W];
  for (int l = 0; l < W; ++l) on_[l] = live[l];
  // Both ends' poses transposed to lane order, so that the vector loop reads them with
  // plain vector loads (no element-by-element gathers).
  alignas(64) double A[kPoseSize][W];
  alignas(64) double B[kPoseSize][W];
  transpose_poses(pose, bk.first, A);
  transpose_poses(pose, bk.second, B);
  alignas(64) double o[9][W];  // the lanes' BeamEndLoads, component by component
  alignas(64) double D[3][W];  // the lanes' chords d_b
#pragma omp simd simdlen(8)
  for (int l = 0; l < W; ++l) {
    // 1. Chord.
    const double dx = B[0][l] - A[0][l], dy = B[1][l] - A[1][l], dz = B[2][l] - A[2][l];
    if constexpr (WithVirial) {
      D[0][l] = dx;
      D[1][l] = dy;
      D[2][l] = dz;
    }
    const double L = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double iL = 1.0 / L;
    const double nx = dx * iL, ny = dy * iL, nz = dz * iL;
    // 2. End directions in the world frame and their rotation relative to the chord.
    // Both ends rotate the same n0 (and below t0): e_k = (R_k R_k0ᵀ) n0.
    const Rot R1 = rotation_of(A, l), R2 = rotation_of(B, l);
    const double n0x = bk.n0[0][l], n0y = bk.n0[1][l], n0z = bk.n0[2][l];
    double e1x, e1y, e1z, e2x, e2y, e2z;
    rotate(R1, n0x, n0y, n0z, e1x, e1y, e1z);
    rotate(R2, n0x, n0y, n0z, e2x, e2y, e2z);
    // θ_k = angle(n, e_k) · unit(n × e_k) = (n × e_k) · atan(s/c)/s.
    const double a1x = ny * e1z - nz * e1y, a1y = nz * e1x - nx * e1z, a1z = nx * e1y - ny * e1x;
    const double a2x = ny * e2z - nz * e2y, a2y = nz * e2x - nx * e2z, a2z = nx * e2y - ny * e2x;
    const double s1 = a1x * a1x + a1y * a1y + a1z * a1z;
    const double s2 = a2x * a2x + a2y * a2y + a2z * a2z;
    const double c1 = nx * e1x + ny * e1y + nz * e1z;
    const double c2 = nx * e2x + ny * e2y + nz * e2z;
    const double ic1 = 1.0 / c1, ic2 = 1.0 / c2;
    const double g1 = atan_ratio(s1 * (ic1 * ic1)) * ic1;
    const double g2 = atan_ratio(s2 * (ic2 * ic2)) * ic2;
    const bool ok1 = (c1 > 0.0) & (s1 <= 1e-4 * c1 * c1);
    const bool ok2 = (c2 > 0.0) & (s2 <= 1e-4 * c2 * c2);
    const double th1x = a1x * g1, th1y = a1y * g1, th1z = a1z * g1;
    const double th2x = a2x * g2, th2y = a2y * g2, th2z = a2z * g2;
    // 3. Twist: angle between the reference perpendiculars projected on the plane ⊥ n.
    const double t0x = bk.t0[0][l], t0y = bk.t0[1][l], t0z = bk.t0[2][l];
    double p1x, p1y, p1z, p2x, p2y, p2z;
    rotate(R1, t0x, t0y, t0z, p1x, p1y, p1z);
    rotate(R2, t0x, t0y, t0z, p2x, p2y, p2z);
    const double pn1 = p1x * nx + p1y * ny + p1z * nz;
    const double pn2 = p2x * nx + p2y * ny + p2z * nz;
    const double u1x = p1x - pn1 * nx, u1y = p1y - pn1 * ny, u1z = p1z - pn1 * nz;
    const double u2x = p2x - pn2 * nx, u2y = p2y - pn2 * ny, u2z = p2z - pn2 * nz;
    const double vx = u1y * u2z - u1z * u2y, vy = u1z * u2x - u1x * u2z, vz = u1x * u2y - u1y * u2x;
    const double ys = nx * vx + ny * vy + nz * vz;
    const double xs = u1x * u2x + u1y * u2y + u1z * u2z;
    const double tt = ys / xs;
    const double psi = tt * atan_ratio(tt * tt);
    const bool okp = (xs > 0.0) & (std::abs(ys) <= 0.01 * xs);
    // 4. Internal loads.
    const double L0 = bk.length0[l];
    const double iL0 = bk.inv_length0[l];
    const double EA = bk.axial[l];
    const double kb = bk.bending[l];  // 2EI/L0, I = πr⁴/4
    const double N = EA * ((L - L0) * iL0);
    const double Mt = bk.torsion[l] * psi * iL0;  // GJψ/L0, J = πr⁴/2
    const double m1x = kb * (2.0 * th1x + th2x), m1y = kb * (2.0 * th1y + th2y),
                 m1z = kb * (2.0 * th1z + th2z);
    const double m2x = kb * (th1x + 2.0 * th2x), m2y = kb * (th1y + 2.0 * th2y),
                 m2z = kb * (th1z + 2.0 * th2z);
    const double sx = m1x + m2x, sy = m1y + m2y, sz = m1z + m2z;
    // 5. Loads on the elements; zero for a broken beam (select: no NaN from its geometry).
    const bool on = on_[l] != 0;
    const double f1x = N * nx + (ny * sz - nz * sy) * iL;
    const double f1y = N * ny + (nz * sx - nx * sz) * iL;
    const double f1z = N * nz + (nx * sy - ny * sx) * iL;
    // BeamEndLoads of the lane: force1, torque1, torque2.
    o[0][l] = on ? f1x : 0.0;
    o[1][l] = on ? f1y : 0.0;
    o[2][l] = on ? f1z : 0.0;
    o[3][l] = on ? Mt * nx - m1x : 0.0;
    o[4][l] = on ? Mt * ny - m1y : 0.0;
    o[5][l] = on ? Mt * nz - m1z : 0.0;
    o[6][l] = on ? -m2x - Mt * nx : 0.0;
    o[7][l] = on ? -m2y - Mt * ny : 0.0;
    o[8][l] = on ? -m2z - Mt * nz : 0.0;
    exact[l] = static_cast<std::int64_t>(on & !(ok1 & ok2 & okp));
  }
  store_loads(o, out);
  if constexpr (WithVirial) virial_terms(D, o, vout);
}

BeamRef ref_of(const BeamBatch::Block& bk, int l) {
  BeamRef ref;
  ref.length0 = bk.length0[l];
  ref.radius = bk.radius[l];
  for (int k = 0; k < 3; ++k) {
    ref.dir1[k] = ref.dir2[k] = bk.n0[k][l];
    ref.perp1[k] = ref.perp2[k] = bk.t0[k][l];
  }
  return ref;
}

BeamEnd end_of(const ElementPose& p) {
  BeamEnd e;
  e.position = Vec3(p.x[0], p.x[1], p.x[2]);
  e.rotation = Quat(p.q[0], p.q[1], p.q[2], p.q[3]).toRotationMatrix();
  return e;
}

}  // namespace

#pragma GCC push_options
#pragma GCC optimize("fp-contract=off")
double virial_term(const Vec3& d, const Vec3& f) {
  return dot_as_eigen(d[0], d[1], d[2], f[0], f[1], f[2]);
}
#pragma GCC pop_options

BeamBatch::BeamBatch(const Beams& beams, const std::vector<Quat>& orientation,
                     const BeamMaterial& mat)
    : n_beams_(beams.size()), material_(mat) {
  constexpr double pi = std::numbers::pi;
  const double E = mat.young_modulus, G = mat.shear_modulus;
  bool identity = true;
  for (const Quat& q : orientation) identity = identity && q.coeffs() == Quat::Identity().coeffs();
  if (!identity) {
    inverse0_.resize(orientation.size());
    for (std::size_t i = 0; i < orientation.size(); ++i) inverse0_[i] = orientation[i].conjugate();
  }
  blocks_.resize((n_beams_ + W - 1) / W);
  for (std::size_t b = 0; b < n_beams_; ++b) {
    Block& bk = blocks_[b / W];
    const auto l = static_cast<int>(b % W);
    const BeamRef& ref = beams.ref[b];
    const auto i = static_cast<std::size_t>(beams.first[b]);
    const auto j = static_cast<std::size_t>(beams.second[b]);
    // n0, t0 in the world frame of the initial state, seen from either end.
    const Vec3 n0 = identity ? ref.dir1 : Vec3(orientation[i] * ref.dir1);
    const Vec3 t0 = identity ? ref.perp1 : Vec3(orientation[i] * ref.perp1);
    const Vec3 n0j = identity ? ref.dir2 : Vec3(orientation[j] * ref.dir2);
    const Vec3 t0j = identity ? ref.perp2 : Vec3(orientation[j] * ref.perp2);
    GRANOSIM_CHECK((n0 - n0j).norm() <= 1e-12 && (t0 - t0j).norm() <= 1e-12,
                   "beam " + std::to_string(b) +
                       ": its ends disagree on the reference chord in the initial state "
                       "(beams must be created stress-free)");
    bk.length0[l] = ref.length0;
    bk.radius[l] = ref.radius;
    // As the kernel formed them before they were stored: same operands, same order.
    const double r = ref.radius, L0 = ref.length0;
    const double iL0 = 1.0 / L0;
    const double r2 = r * r;
    bk.inv_length0[l] = iL0;
    bk.axial[l] = E * pi * r2;
    bk.bending[l] = 0.5 * E * pi * r2 * r2 * iL0;
    bk.torsion[l] = 0.5 * G * pi * r2 * r2;
    for (int c = 0; c < 3; ++c) {
      bk.n0[c][l] = n0[c];
      bk.t0[c][l] = t0[c];
    }
    bk.first[l] = beams.first[b];
    bk.second[l] = beams.second[b];
  }
}

void BeamBatch::poses(const Elements& el, HugeVector<ElementPose>& pose) const {
  const auto n = static_cast<std::int64_t>(el.size());
  if (inverse0_.empty()) {
#pragma omp for schedule(dynamic, 2048)
    for (std::int64_t i = 0; i < n; ++i) {
      const auto u = static_cast<std::size_t>(i);
      pose[u] = pose_of(el.position[u], el.orientation[u]);
    }
  } else {
#pragma omp for schedule(dynamic, 2048)
    for (std::int64_t i = 0; i < n; ++i) {
      const auto u = static_cast<std::size_t>(i);
      pose[u] = pose_of(el.position[u], el.orientation[u] * inverse0_[u]);
    }
  }
}

void BeamBatch::evaluate_blocks(std::size_t k0, std::size_t k1, const HugeVector<ElementPose>& pose,
                                Beams& beams, const BeamMaterial& mat, double* virial) const {
  if (k0 >= k1) return;
  GRANOSIM_CHECK(
      mat.young_modulus == material_.young_modulus && mat.shear_modulus == material_.shear_modulus,
      "beam batch evaluated with another material than its stiffnesses were formed with");
  const double* P = pose[0].x;
  double* out = beams.load.data()->force1.data();  // 9 doubles per beam (BeamEndLoads)
  const auto scalar = [&](const Block& bk, int l, std::size_t b) {
    if (!beams.intact[b]) {
      beams.load[b] = BeamEndLoads::zero();
      if (virial) virial[b] = 0.0;
      return;
    }
    const BeamEnd e1 = end_of(pose[static_cast<std::size_t>(bk.first[l])]);
    const BeamEnd e2 = end_of(pose[static_cast<std::size_t>(bk.second[l])]);
    const BeamLoads L = beam_loads(e1, e2, ref_of(bk, l), mat);
    beams.load[b] = BeamEndLoads{L.force1, L.torque1, L.torque2};
    if (virial) virial[b] = virial_term(Vec3(e2.position - e1.position), L.force1);
  };
  for (std::size_t k = k0; k < k1; ++k) {
    const Block& bk = blocks_[k];
    const std::size_t b0 = k * W;
    if (b0 + W > n_beams_) {  // the partial last block: the reference law lane by lane
      for (std::size_t b = b0; b < n_beams_; ++b) scalar(bk, static_cast<int>(b - b0), b);
      continue;
    }
    if (k + kPoseAhead < k1) prefetch_poses(P, blocks_[k + kPoseAhead]);
    if (k + kBlockAhead < k1) prefetch_block(blocks_[k + kBlockAhead]);
    std::int64_t exact[W];
    if (virial) {
      evaluate_block<true>(P, bk, beams.intact.data() + b0, out + 9 * b0, virial + b0, exact);
    } else {
      evaluate_block<false>(P, bk, beams.intact.data() + b0, out + 9 * b0, nullptr, exact);
    }
    for (int l = 0; l < W; ++l)
      if (exact[l]) scalar(bk, l, b0 + static_cast<std::size_t>(l));
  }
}

}  // namespace granosim

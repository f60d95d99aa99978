#include "core/integrate/simulation.hpp"

#include <omp.h>

#if defined(__AVX512VL__) && defined(__FMA__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>

#include "core/state/error.hpp"

namespace granosim {

namespace {

// Exact exponential map of a rotation vector: the unit quaternion of angle |w|,
// (cos(|w|/2), w · sin(|w|/2)/|w|). Time steps rotate an element by far less than 0.02 rad:
// there both are Taylor series in |w|² (truncation below 1e-20, exact in double) with no
// square root or trigonometric call; larger angles take the library functions.
Quat rotation_quaternion(const Vec3& w) {
  const double a2 = w.squaredNorm();
  if (a2 <= 4e-4) {
    const double h2 = 0.25 * a2;  // (|w|/2)²
    constexpr double c2 = 1.0 / 2, c4 = 1.0 / 24, c6 = 1.0 / 720, c8 = 1.0 / 40320;
    constexpr double s3 = 1.0 / 6, s5 = 1.0 / 120, s7 = 1.0 / 5040, s9 = 1.0 / 362880;
    const double c = 1.0 - h2 * (c2 - h2 * (c4 - h2 * (c6 - h2 * c8)));
    const double s = 0.5 * (1.0 - h2 * (s3 - h2 * (s5 - h2 * (s7 - h2 * s9))));  // sin(h)/|w|
    return Quat(c, s * w.x(), s * w.y(), s * w.z());
  }
  const double angle = std::sqrt(a2);
  const double half = 0.5 * angle;
  const double s = std::sin(half) / angle;
  return Quat(std::cos(half), s * w.x(), s * w.y(), s * w.z());
}

// Cundall non-viscous ("local") damping: F − α |F| sign(v), per component.
inline Vec3 local_damping(const Vec3& f, const Vec3& v, double alpha) {
  Vec3 out;
  for (int k = 0; k < 3; ++k) {
    // sign(v) without branches (velocity signs are unpredictable in a vibrating sample).
    const double sv = static_cast<double>(v[k] > 0.0) - static_cast<double>(v[k] < 0.0);
    out[k] = f[k] - alpha * std::abs(f[k]) * sv;
  }
  return out;
}

}  // namespace

double stable_time_step(const Elements& el, const Beams& beams, const BeamMaterial& mat) {
  double dt = kInfinity;
  for (std::size_t b = 0; b < beams.size(); ++b) {
    if (!beams.intact[b]) continue;
    const double m = std::min(el.mass[static_cast<std::size_t>(beams.first[b])],
                              el.mass[static_cast<std::size_t>(beams.second[b])]);
    dt = std::min(dt, std::sqrt(m / axial_stiffness(beams.ref[b], mat)));
  }
  return dt;
}

Simulation::Simulation(Elements elements, Beams beams_in, const RunConfig& cfg)
    : el(std::move(elements)), beams(std::move(beams_in)), config(cfg) {
  incidence = Incidence::build(el.size(), beams);
  beam_material = BeamMaterial::from(config.beam.young_modulus, config.beam.poisson_ratio);
  dt_stable = stable_time_step(el, beams, beam_material);
  const auto& in = config.integrator;
  if (in.auto_time_step) {
    if (!std::isfinite(dt_stable) || !(dt_stable > 0.0)) {
      throw UserError(
          beams.size() == 0
              ? "integrator.time_step: 'auto' needs at least one beam to estimate the time step; "
                "give a fixed time step for a sample without beams"
              : "integrator.time_step: 'auto' found no usable beam stiffness (sqrt(m/k) = " +
                    [&] {
                      std::ostringstream os;
                      os << dt_stable;
                      return os.str();
                    }() +
                    " s): check beam.young_modulus, beam.radius_ratio and material.density");
    }
    dt = in.safety * dt_stable;
  } else {
    dt = in.time_step;
  }
  position0 = el.position;
  fixed.assign(el.size(), 0);
  pose_.resize(el.size());
  batch_ = BeamBatch(beams, el.orientation, beam_material);
  build_gather_plan();
  mean_stress.assign(el.size(), 0.0);
  critical_step.assign(el.size(), -1);
  unbreakable.assign(el.size(), 0);
  broken_step.assign(beams.size(), -1);
  // Runaway threshold: 0.2 × the bar wave speed √(E_μ/ρ) of the beams (no physical element
  // of a quasi-static or indentation run comes near it), unless the deck gives one.
  if (in.max_speed > 0.0) {
    guard_speed_ = in.max_speed;
  } else {
    const double rho = el.size()
                           ? el.mass[0] / (4.0 / 3.0 * std::numbers::pi * std::pow(el.radius[0], 3))
                           : config.material.density;
    guard_speed_ = 0.2 * std::sqrt(std::max(config.beam.young_modulus, 1.0) / rho);
  }
}

Stage* Simulation::add_stage(std::unique_ptr<Stage> s) {
  stages.push_back(std::move(s));
  stages.back()->attached(*this);
  return stages.back().get();
}

void Simulation::rebuild_fixed() {
  std::fill(fixed.begin(), fixed.end(), 0);
  for (const auto& s : stages) s->hold(*this);
}

void Simulation::build_gather_plan() {
  const std::size_t n = el.size();
  const auto team = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
  chunk_blocks_ = std::clamp(batch_.block_count() / (8 * team), kMinChunkBlocks, kMaxChunkBlocks);
  const std::size_t beams_per_chunk = chunk_blocks_ * BeamBatch::kLanes;
  const std::size_t n_chunks =
      std::max<std::size_t>(1, (batch_.block_count() + chunk_blocks_ - 1) / chunk_blocks_);
  std::vector<std::uint32_t>& last = last_chunk_;
  last.assign(n, 0);
  first_chunk_.assign(n, 0);
  chunk_offset_.assign(n_chunks + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = incidence.offset[i], b = incidence.offset[i + 1];
    if (a < b) {  // incidence lists are sorted by beam index
      first_chunk_[i] =
          static_cast<std::uint32_t>(static_cast<std::size_t>(incidence.beam[a]) / beams_per_chunk);
      last[i] = static_cast<std::uint32_t>(static_cast<std::size_t>(incidence.beam[b - 1]) /
                                           beams_per_chunk);
    }
    ++chunk_offset_[last[i] + 1];
  }
  for (std::size_t c = 0; c < n_chunks; ++c) chunk_offset_[c + 1] += chunk_offset_[c];
  chunk_element_.resize(n);
  std::vector<std::size_t> fill(chunk_offset_.begin(), chunk_offset_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) chunk_element_[fill[last[i]]++] = static_cast<Index>(i);
  clock_ = std::make_unique<ChunkClock>();
  clock_->done = std::vector<std::atomic<std::uint8_t>>(n_chunks);
}

// Sum of the loads of element i's beams, in the fixed (increasing beam index) order of its
// incidence list: the same for any thread count (no floating-point atomics).
void Simulation::gather(std::size_t i) {
  if (compute_virial) {
    gather_loads<true>(i);
  } else {
    gather_loads<false>(i);
  }
}

// One body for both: the virial terms compile away when Virial is false.
template <bool Virial>
void Simulation::gather_loads(std::size_t i) {
  Vec3 f = Vec3::Zero();
  Vec3 t = Vec3::Zero();
  double s = 0.0;
  for (std::size_t k = incidence.offset[i]; k < incidence.offset[i + 1]; ++k) {
    const auto b = static_cast<std::size_t>(incidence.beam[k]);
    const int side = incidence.side[k];
    // The beam's 9 packed doubles (BeamEndLoads): force1, torque1, torque2.
    const double* ld = beams.load[b].force1.data();
    const Vec3 f1(ld[0], ld[1], ld[2]);
    // Branch-free: ±force1 (the sign flip is exact: 1 − 2·side is ±1) and the torque of this
    // end (the side pattern of an element's beams is irregular: a branch mispredicts).
    f += static_cast<double>(1 - 2 * side) * f1;
    const double* tq = ld + 3 + 3 * side;
    t += Vec3(tq[0], tq[1], tq[2]);
    // r · f summed as detail::virial_trace does, d_b · force1 formed by the force loop.
    if (!Virial || !beams.intact[b]) continue;
    s += beam_virial_[b];
  }
  el.force[i] = f;
  el.torque[i] = t;
  if (Virial) virial[i] = s;
}

// gather() of kGatherGroup elements with their sums interleaved in one loop. Each sum is a
// chain of dependent additions (its order is fixed) over records scattered in memory, so one
// element alone leaves the floating-point units idle while a load or an addition's latency
// passes; independent chains fill them. The operations per element are those of
// gather_loads<false>: f ← fma(±1, force1, f) (exact multiplication, so one rounding as in
// f + (±force1)) and t ← t + torque, lane by lane on 256-bit vectors whose fourth lane is
// masked to zero; the virial term as in gather_loads<true>. Same bits as gather() of each.
void Simulation::gather_group(const std::size_t* ids) {
  if (compute_virial) {
    gather_interleaved<true>(ids);
  } else {
    gather_interleaved<false>(ids);
  }
}

template <bool Virial>
void Simulation::gather_interleaved(const std::size_t* ids) {
  constexpr int K = kGatherGroup;
#if defined(__AVX512VL__) && defined(__FMA__)
  // 9 packed doubles per beam; none without beams (data() is then null: no member access).
  const double* L = beams.load.empty() ? nullptr : beams.load.data()->force1.data();
  const Index* beam = incidence.beam.data();
  const std::uint8_t* side = incidence.side.data();
  constexpr __mmask8 k3 = 0x7;
  const auto add = [&](std::size_t k, __m256d& f, __m256d& t, double& v) {
    const auto b = static_cast<std::size_t>(beam[k]);
    const double* r = L + 9 * b;
    const int s = side[k];
    f = _mm256_fmadd_pd(_mm256_set1_pd(static_cast<double>(1 - 2 * s)),
                        _mm256_maskz_loadu_pd(k3, r), f);
    t = _mm256_add_pd(t, _mm256_maskz_loadu_pd(k3, r + 3 + 3 * s));
    if (!Virial || !beams.intact[b]) return;
    v += beam_virial_[b];  // d_b · force1, formed by the force loop
  };
  __m256d f[K], t[K];
  double v[K];
  std::size_t k[K], end[K];
  std::size_t common = ~std::size_t{0};
  for (int e = 0; e < K; ++e) {
    f[e] = _mm256_setzero_pd();
    t[e] = _mm256_setzero_pd();
    v[e] = 0.0;
    k[e] = incidence.offset[ids[e]];
    end[e] = incidence.offset[ids[e] + 1];
    common = std::min(common, end[e] - k[e]);
  }
  for (std::size_t n = 0; n < common; ++n)
    for (int e = 0; e < K; ++e) add(k[e] + n, f[e], t[e], v[e]);
  for (int e = 0; e < K; ++e) {
    for (std::size_t m = k[e] + common; m < end[e]; ++m) add(m, f[e], t[e], v[e]);
    _mm256_mask_storeu_pd(el.force[ids[e]].data(), k3, f[e]);
    _mm256_mask_storeu_pd(el.torque[ids[e]].data(), k3, t[e]);
    if (Virial) virial[ids[e]] = v[e];
  }
#else
  for (int e = 0; e < K; ++e) gather_loads<Virial>(ids[e]);
#endif
}

// gather() of the listed elements, in order, kGatherGroup at a time.
void Simulation::gather_list(const std::vector<Index>& list) {
  std::size_t k = 0;
  for (; k + kGatherGroup <= list.size(); k += kGatherGroup) {
    std::size_t group[kGatherGroup];
    for (int e = 0; e < kGatherGroup; ++e) group[e] = static_cast<std::size_t>(list[k + e]);
    gather_group(group);
  }
  for (; k < list.size(); ++k) gather(static_cast<std::size_t>(list[k]));
}

// Chunk c is evaluated: publish it, and move the mark past every chunk finished so far.
void Simulation::ChunkClock::finish(std::size_t c) {
  done[c].store(1, std::memory_order_release);
  std::size_t m = mark.load(std::memory_order_acquire);
  while (m < done.size() && done[m].load(std::memory_order_acquire) != 0) {
    if (mark.compare_exchange_weak(m, m + 1, std::memory_order_acq_rel)) ++m;
  }
}

// Every chunk from `first` up to `last` (finished by the caller) is evaluated.
bool Simulation::ChunkClock::ready(std::size_t first, std::size_t last) const {
  for (std::size_t k = std::max(first, mark.load(std::memory_order_acquire)); k < last; ++k)
    if (done[k].load(std::memory_order_acquire) == 0) return false;
  return true;
}

void Simulation::beam_forces() {
  const std::size_t n_chunks = chunk_offset_.size() - 1;
  const std::size_t n_blocks = batch_.block_count();
  ChunkClock& clock = *clock_;
#pragma omp parallel
  {
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
    const auto tid = static_cast<std::size_t>(omp_get_thread_num());
#pragma omp single
    {
      if (deferred_.size() < nt) deferred_.resize(nt);
      if (ready_.size() < nt) ready_.resize(nt);
      clock.next.store(0, std::memory_order_relaxed);
      clock.mark.store(0, std::memory_order_relaxed);
      for (auto& d : clock.done) d.store(0, std::memory_order_relaxed);
      if (compute_virial) {
        virial.resize(el.size());
        beam_virial_.resize(beams.size());
      }
    }
    batch_.poses(el, pose_);  // ends with a barrier: every pose is ready
    // Chunks are taken in increasing order by whichever thread is free, so that a core slowed
    // by other work on the machine takes fewer of them. An element is gathered by the thread
    // that evaluated its last chunk as soon as all its chunks are evaluated (at once, or
    // after one of this thread's later chunks); the rest after the barrier.
    std::vector<Index>& pending = deferred_[tid];
    std::vector<Index>& ready = ready_[tid];
    pending.clear();
    for (;;) {
      const std::size_t c = clock.next.fetch_add(1, std::memory_order_relaxed);
      if (c >= n_chunks) break;
      batch_.evaluate_blocks(c * chunk_blocks_, std::min(n_blocks, (c + 1) * chunk_blocks_), pose_,
                             beams, beam_material, compute_virial ? beam_virial_.data() : nullptr);
      clock.finish(c);
      ready.clear();
      std::size_t kept = 0;
      for (const Index i : pending) {
        const auto u = static_cast<std::size_t>(i);
        if (clock.ready(first_chunk_[u], last_chunk_[u]))
          ready.push_back(i);
        else
          pending[kept++] = i;
      }
      pending.resize(kept);
      for (std::size_t k = chunk_offset_[c]; k < chunk_offset_[c + 1]; ++k) {
        const Index i = chunk_element_[k];
        (clock.ready(first_chunk_[static_cast<std::size_t>(i)], c) ? ready : pending).push_back(i);
      }
      gather_list(ready);
    }
#pragma omp barrier
    // What is left of every thread's pending list, shared out evenly (every beam load is
    // final now, and who gathers an element does not change a bit of its sum).
    std::size_t total = 0;
    for (std::size_t t = 0; t < nt; ++t) total += deferred_[t].size();
    const std::size_t from = total * tid / nt, to = total * (tid + 1) / nt;
    ready.clear();
    std::size_t base = 0;
    for (std::size_t t = 0; t < nt && base < to; base += deferred_[t].size(), ++t) {
      const std::vector<Index>& d = deferred_[t];
      for (std::size_t k = std::max(from, base); k < std::min(to, base + d.size()); ++k)
        ready.push_back(d[k - base]);
    }
    gather_list(ready);
  }
}

void Simulation::compute_forces() {
  contact_loads.clear();
  beam_forces();
  for (auto& s : stages) s->add_forces(*this);
  for (auto& s : stages) s->after_forces(*this);
}

// Half kick of element i: v += h F/m, ω += h T/I with the damped loads and fixed components.
inline void Simulation::kick_one(std::size_t i, double h, bool local, double alpha) {
  const std::uint8_t mask = fixed[i];
  if (mask == kFixAll) return;
  Vec3 f = el.force[i];
  Vec3 t = el.torque[i];
  if (local) {
    f = local_damping(f, el.velocity[i], alpha);
    t = local_damping(t, el.angular_velocity[i], alpha);
  }
  Vec3& v = el.velocity[i];
  Vec3& w = el.angular_velocity[i];
  v += (h / el.mass[i]) * f;
  w += (h / el.inertia[i]) * t;
  for (int k = 0; k < 3; ++k) {
    if (mask & (1u << k)) v[k] = 0.0;
    if (mask & (8u << k)) w[k] = 0.0;
  }
}

// Drift of element i over dt. Damped velocity Verlet (DESIGN.md 3.3): x += dt v + β dt²/2 a;
// v already holds v + dt/2 a, so the extra term is (β − 1) dt²/2 a (0 for β = 1).
// Kept out of line: inlined into kick_drift(), the compiler fuses the position update's
// multiply-adds differently (other bits, and Cundall damping amplifies them).
__attribute__((noinline)) void Simulation::drift_one(std::size_t i, double extra) {
  const std::uint8_t mask = fixed[i];
  if (mask == kFixAll) return;
  const double h = dt;
  Vec3 dx = h * el.velocity[i];
  Vec3 dw = h * el.angular_velocity[i];
  if (extra != 0.0) {
    dx += (extra / el.mass[i]) * el.force[i];
    dw += (extra / el.inertia[i]) * el.torque[i];
  }
  for (int k = 0; k < 3; ++k) {
    if (mask & (1u << k)) dx[k] = 0.0;
    if (mask & (8u << k)) dw[k] = 0.0;
  }
  el.position[i] += dx;
  // q ← exp(ω dt / 2) ⊗ q (quaternion exponential of the half rotation vector), renormalised.
  Quat q = rotation_quaternion(dw) * el.orientation[i];
  // Renormalised: a product of unit quaternions is unit to round-off, |q|² = 1 + ε with
  // ε ~ 1e-16, where one Newton step for 1/√(1 + ε), (3 − |q|²)/2, is exact to O(ε²) and
  // needs no square root or division (this drift is a chain of dependent operations).
#if defined(__AVX512VL__) && defined(__FMA__)
  // The product leaves q as two 128-bit halves (x, y) and (z, w); squaredNorm() would read
  // them back as one 256-bit vector, a store-forwarding stall (a quarter of this drift). The
  // same operations on the halves: |q|² = (x² + z²) + (y² + w²), Eigen's reduction order,
  // with the squares rounded (the empty asm keeps the compiler from fusing them into the sum).
  const __m128d lo = _mm_loadu_pd(q.coeffs().data()), hi = _mm_loadu_pd(q.coeffs().data() + 2);
  __m128d sq_lo = _mm_mul_pd(lo, lo), sq_hi = _mm_mul_pd(hi, hi);
  asm("" : "+x"(sq_lo), "+x"(sq_hi));
  const __m128d sum = _mm_add_pd(sq_lo, sq_hi);
  const double n2 = _mm_cvtsd_f64(sum) + _mm_cvtsd_f64(_mm_unpackhi_pd(sum, sum));
  if (std::abs(n2 - 1.0) < 1e-8) {
    const __m128d c = _mm_set1_pd(0.5 * (3.0 - n2));
    double* out = el.orientation[i].coeffs().data();
    _mm_storeu_pd(out, _mm_mul_pd(lo, c));
    _mm_storeu_pd(out + 2, _mm_mul_pd(hi, c));
    return;
  }
#else
  const double n2 = q.squaredNorm();
  if (std::abs(n2 - 1.0) < 1e-8) {
    q.coeffs() *= 0.5 * (3.0 - n2);
    el.orientation[i] = q;
    return;
  }
#endif
  q.normalize();
  el.orientation[i] = q;
}

void Simulation::kick(double h) {
  const auto n = static_cast<std::int64_t>(el.size());
  const bool local = config.integrator.damping == DampingKind::local;
  const double alpha = config.integrator.alpha;
#pragma omp parallel for schedule(dynamic, 2048)
  for (std::int64_t i = 0; i < n; ++i) kick_one(static_cast<std::size_t>(i), h, local, alpha);
}

// Steps 1 and 2 in one pass over the elements (nothing acts between them): the same
// operations per element as kick() then a drift, with one sweep of the element arrays.
void Simulation::kick_drift(double h) {
  const auto n = static_cast<std::int64_t>(el.size());
  const auto& in = config.integrator;
  const bool local = in.damping == DampingKind::local;
  const double alpha = in.alpha;
  const double extra = (in.damping == DampingKind::beta) ? (in.beta - 1.0) * 0.5 * dt * dt : 0.0;
#pragma omp parallel for schedule(dynamic, 2048)
  for (std::int64_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    kick_one(u, h, local, alpha);
    drift_one(u, extra);
  }
}

void Simulation::advance() {
  kick_drift(0.5 * dt);
  time += dt;
  ++step;
  for (auto& s : stages) s->prescribe(*this);
  compute_forces();
  kick(0.5 * dt);
  for (auto& s : stages) s->constrain(*this);
}

double Simulation::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < el.size(); ++i) {
    e += 0.5 * el.mass[i] * el.velocity[i].squaredNorm() +
         0.5 * el.inertia[i] * el.angular_velocity[i].squaredNorm();
  }
  return e;
}

bool Simulation::state_is_finite() const {
  const auto n = static_cast<std::int64_t>(el.size());
  int bad = 0;
#pragma omp parallel for schedule(static) reduction(| : bad)
  for (std::int64_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (!el.position[u].allFinite() || !el.velocity[u].allFinite() ||
        !el.orientation[u].coeffs().allFinite() || !el.angular_velocity[u].allFinite() ||
        !el.force[u].allFinite() || !el.torque[u].allFinite())
      bad = 1;
  }
  return bad == 0;
}

void Simulation::check_stability() const {
  const auto n = static_cast<std::int64_t>(el.size());
  double vmax = 0.0;
  int bad = 0;
#pragma omp parallel for schedule(static) reduction(max : vmax) reduction(| : bad)
  for (std::int64_t i = 0; i < n; ++i) {
    const double v2 = el.velocity[i].squaredNorm();
    const double w = el.angular_velocity[i].norm() * el.radius[i];
    if (!el.position[i].allFinite() || !std::isfinite(v2) || !std::isfinite(w)) bad = 1;
    vmax = std::max(vmax, std::max(std::sqrt(v2), w));
  }
  if (!bad && vmax <= guard_speed_) return;
  std::ostringstream os;
  os << "numerical instability at step " << step << " (t = " << time << " s): ";
  if (bad) {
    os << "non-finite positions or velocities";
  } else {
    os << "runaway kinetic energy, an element moves at " << vmax << " m/s (guard " << guard_speed_
       << " m/s, integrator.max_speed)";
  }
  os << ". Time step dt = " << dt << " s is " << dt / dt_stable
     << " x the stability estimate sqrt(m/k) = " << dt_stable << " s";
  if (dt > 0.3 * dt_stable) {
    os << "; the time step is the likely cause: lower integrator.time_step or "
          "integrator.safety (auto uses 0.1)";
  } else {
    os << "; the time step looks safe: check the damping setting (integrator.damping, "
          "alpha, beta) and the imposed loads";
  }
  throw NumericalError(os.str());
}

RunResult Simulation::run() {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const auto& stop = config.stop;
  const auto& out = config.output;
  RunResult res;
  compute_forces();
  if (on_output) on_output(*this);
  if (on_snapshot) on_snapshot(*this);
  auto last_progress = t0;
  std::int64_t last_progress_step = 0;
  std::int64_t last_output = 0, last_snapshot = 0;
  try {
    while (true) {
      std::string reason;
      if (interrupt && interrupt->load(std::memory_order_relaxed)) {
        reason = "interrupted";
      } else if (step >= stop.max_steps) {
        reason = "max_steps";
      } else if (time >= stop.max_time) {
        reason = "max_time";
      } else {
        for (auto& s : stages)
          if (s->wants_stop(*this, reason)) break;
      }
      if (!reason.empty()) {
        res.stop_reason = reason;
        break;
      }
      advance();
      const bool curve_now = step % out.curve_every == 0 && on_output;
      const bool field_now = out.field_every > 0 && step % out.field_every == 0 && on_snapshot;
      // The guard also runs before every output, so that no curve row or snapshot is written
      // from a state that blew up since the last check.
      if (step % config.integrator.guard_interval == 0 || curve_now || field_now)
        check_stability();
      if (curve_now) {
        on_output(*this);
        last_output = step;
      }
      if (field_now) {
        on_snapshot(*this);
        last_snapshot = step;
      }
      if (on_progress && (step & 63) == 0) {
        const auto now = clock::now();
        const double el_s = std::chrono::duration<double>(now - last_progress).count();
        if (el_s >= 1.0) {
          double frac = static_cast<double>(step) / static_cast<double>(stop.max_steps);
          if (std::isfinite(stop.max_time)) frac = std::max(frac, time / stop.max_time);
          for (const auto& s : stages) frac = std::max(frac, s->progress(*this));
          on_progress(*this, std::min(frac, 1.0),
                      static_cast<double>(step - last_progress_step) / el_s);
          last_progress = now;
          last_progress_step = step;
        }
      }
    }
    check_stability();
  } catch (const NumericalError&) {
    // The last state, for a look at what went wrong, unless it is no longer finite (then the
    // last snapshot on file is the last one written before the blow-up).
    if (on_snapshot && state_is_finite()) on_snapshot(*this);
    throw;
  }
  if (on_output && last_output != step) on_output(*this);
  if (on_snapshot && last_snapshot != step) on_snapshot(*this);
  res.steps = step;
  res.time = time;
  res.wall_seconds = std::chrono::duration<double>(clock::now() - t0).count();
  return res;
}

}  // namespace granosim

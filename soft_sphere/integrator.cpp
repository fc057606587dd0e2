#include "soft_sphere/integrator.hpp"

#include "core/cavity.hpp"

#if MILLSIM_HAS_AVX2_COPY
#include <immintrin.h>
#endif

namespace millsim::soft {

namespace {

// Each coordinate on its own, so the loop vectorises; a block of four balls is twelve
// coordinates, in which gravity's period of three repeats. Inlined into each copy below, which
// compiles it for its own instruction set.
template <bool kPendingKick, bool kFriction>
[[gnu::always_inline]] inline void kick_loop(std::size_t count3, double* __restrict x, double* __restrict v,
                                             double* __restrict f, double* __restrict w, double* __restrict tq, double dt,
                                             double kick_v, double kick_w, const double* g3) {
  double g12[12];
  for (int j = 0; j < 12; ++j) g12[j] = g3[j % 3];
  auto one = [&](std::size_t k, double g) {
    if constexpr (kPendingKick) v[k] += kick_v * f[k] + g;
    v[k] += kick_v * f[k] + g;
    x[k] += dt * v[k];
    f[k] = 0;
    if constexpr (kFriction) {
      if constexpr (kPendingKick) w[k] += kick_w * tq[k];
      w[k] += kick_w * tq[k];
      tq[k] = 0;
    }
  };
  std::size_t k = 0;
  for (; k + 12 <= count3; k += 12)
    for (std::size_t j = 0; j < 12; ++j) one(k + j, g12[j]);
  for (std::size_t j = 0; k < count3; ++k, ++j) one(k, g12[j]);  // fewer than 12 left
}

using KickFn = void (*)(std::size_t, double*, double*, double*, double*, double*, double, double, double, const double*);

template <bool kPendingKick, bool kFriction>
void kick_baseline(std::size_t count3, double* __restrict x, double* __restrict v, double* __restrict f,
                   double* __restrict w, double* __restrict tq, double dt, double kick_v, double kick_w, const double* g3) {
  kick_loop<kPendingKick, kFriction>(count3, x, v, f, w, tq, dt, kick_v, kick_w, g3);
}

/// The scan's constants: the vial at the step's end and the free room.
struct ScanFrame {
  double c[3], a[3], side_free, cap_free;
};

// One ball of the scan (the baseline, and the AVX2 copy's last balls): its squared displacement
// into max_disp2 (a plain compare: std::fmax is a libm call), and whether it needs the wall stage.
// A free slot is -1 (sign bit set): the three ANDed are >= 0 when any holds a contact.
inline bool scan_one(const double* p, const double* q, const std::int32_t* slot, const ScanFrame& fr, double& max_disp2) {
  const double e0 = p[0] - q[0], e1 = p[1] - q[1], e2 = p[2] - q[2];
  const double disp2 = (e0 * e0 + e1 * e1) + e2 * e2;
  max_disp2 = disp2 > max_disp2 ? disp2 : max_disp2;
  const bool contact = (slot[0] & slot[1] & slot[2]) >= 0;
  return contact | !clear_of_walls(p[0] - fr.c[0], p[1] - fr.c[1], p[2] - fr.c[2], fr.a[0], fr.a[1], fr.a[2], fr.side_free,
                                   fr.cap_free);
}

/// Balls [from, count) one by one, continuing `out` (the list appended without a branch).
inline void scan_rest(std::size_t from, std::size_t count, const double* x, const double* x_build, const std::int32_t* slot,
                      const ScanFrame& fr, std::int32_t first, std::int32_t* near, DriftScan& out) {
  for (std::size_t b = from; b < count; ++b) {
    near[out.near] = first + static_cast<std::int32_t>(b);
    out.near += scan_one(x + 3 * b, x_build + 3 * b, slot + 3 * b, fr, out.max_disp2);
  }
}

DriftScan scan_baseline(std::size_t count, const double* x, const double* x_build, const std::int32_t* slot,
                        const ScanFrame& fr, std::int32_t first, std::int32_t* near) {
  DriftScan out;
  scan_rest(0, count, x, x_build, slot, fr, first, near, out);
  return out;
}

// One entry of the first pass (the baseline, and the AVX2 copy's last entries): |x_i - x_j|^2
// in Eigen's order for a Vec3 (x and y first), as the pair stage computes it; the entry is
// ball i, ball j and the pair's index k, whose contact state is states[3 k].
inline bool touching_one(const std::int32_t* entry, const std::int32_t* states, const double* x, double contact2) {
  const double* p = x + 3 * static_cast<std::ptrdiff_t>(entry[0]);
  const double* q = x + 3 * static_cast<std::ptrdiff_t>(entry[1]);
  const double d0 = p[0] - q[0], d1 = p[1] - q[1], d2 = p[2] - q[2];
  return !((d0 * d0 + d1 * d1) + d2 * d2 >= contact2) | (states[3 * static_cast<std::ptrdiff_t>(entry[2])] >= 0);
}

inline std::size_t touching_rest(std::size_t from, std::size_t count, const std::int32_t* reach, const std::int32_t* states,
                                 const double* x, double contact2, std::int32_t* touching, std::size_t n) {
  for (std::size_t e = from; e < count; ++e) {
    touching[n] = reach[3 * e + 2];
    n += touching_one(reach + 3 * e, states, x, contact2);
  }
  return n;
}

std::size_t touching_baseline(std::size_t count, const std::int32_t* reach, const std::int32_t* states, const double* x,
                              double contact2, std::int32_t* touching) {
  return touching_rest(0, count, reach, states, x, contact2, touching, 0);
}

using TouchFn = std::size_t (*)(std::size_t, const std::int32_t*, const std::int32_t*, const double*, double, std::int32_t*);

using ScanFn = DriftScan (*)(std::size_t, const double*, const double*, const std::int32_t*, const ScanFrame&, std::int32_t,
                             std::int32_t*);

#if MILLSIM_HAS_AVX2_COPY
template <bool kPendingKick, bool kFriction>
[[gnu::target("avx2")]] void kick_avx2(std::size_t count3, double* __restrict x, double* __restrict v,
                                       double* __restrict f, double* __restrict w, double* __restrict tq, double dt,
                                       double kick_v, double kick_w, const double* g3) {
  kick_loop<kPendingKick, kFriction>(count3, x, v, f, w, tq, dt, kick_v, kick_w, g3);
}

// Four balls at a time, lane by lane the operations of scan_one in its order (GCC does not
// vectorise the scalar loop: three coordinates per ball, interleaved). MAXPD(a, b) is
// a > b ? a : b, scan_one's compare; a maximum does not depend on the order it is taken in
// (NaNs are passed over by both), so the lanes' maxima combined at the end give scan_one's.
[[gnu::target("avx2")]] DriftScan scan_avx2(std::size_t count, const double* x, const double* x_build,
                                            const std::int32_t* slot, const ScanFrame& fr, std::int32_t first,
                                            std::int32_t* near) {
  const __m256d c0 = _mm256_set1_pd(fr.c[0]), c1 = _mm256_set1_pd(fr.c[1]), c2 = _mm256_set1_pd(fr.c[2]);
  const __m256d a0 = _mm256_set1_pd(fr.a[0]), a1 = _mm256_set1_pd(fr.a[1]), a2 = _mm256_set1_pd(fr.a[2]);
  const __m256d cap = _mm256_set1_pd(fr.cap_free), side2 = _mm256_set1_pd(fr.side_free * fr.side_free);
  const __m256d sign = _mm256_set1_pd(-0.0);
  __m256d m = _mm256_setzero_pd();
  DriftScan out;
  std::size_t b = 0;
  for (; b + 4 <= count; b += 4) {
    const double* p = x + 3 * b;
    const double* q = x_build + 3 * b;
    const __m256d X = _mm256_set_pd(p[9], p[6], p[3], p[0]), Y = _mm256_set_pd(p[10], p[7], p[4], p[1]),
                  Z = _mm256_set_pd(p[11], p[8], p[5], p[2]);
    const __m256d e0 = _mm256_sub_pd(X, _mm256_set_pd(q[9], q[6], q[3], q[0])),
                  e1 = _mm256_sub_pd(Y, _mm256_set_pd(q[10], q[7], q[4], q[1])),
                  e2 = _mm256_sub_pd(Z, _mm256_set_pd(q[11], q[8], q[5], q[2]));
    const __m256d disp2 =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(e0, e0), _mm256_mul_pd(e1, e1)), _mm256_mul_pd(e2, e2));
    m = _mm256_max_pd(disp2, m);
    const __m256d dx = _mm256_sub_pd(X, c0), dy = _mm256_sub_pd(Y, c1), dz = _mm256_sub_pd(Z, c2);
    const __m256d xi = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, a0), _mm256_mul_pd(dy, a1)), _mm256_mul_pd(dz, a2));
    const __m256d d2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    const __m256d clear = _mm256_and_pd(_mm256_cmp_pd(_mm256_andnot_pd(sign, xi), cap, _CMP_LE_OQ),
                                        _mm256_cmp_pd(_mm256_sub_pd(d2, _mm256_mul_pd(xi, xi)), side2, _CMP_LE_OQ));
    const int clear_bits = _mm256_movemask_pd(clear);
    for (int j = 0; j < 4; ++j) {
      const std::int32_t* s = slot + 3 * (b + static_cast<std::size_t>(j));
      const bool contact = (s[0] & s[1] & s[2]) >= 0;
      near[out.near] = first + static_cast<std::int32_t>(b) + j;
      out.near += contact | !((clear_bits >> j) & 1);
    }
  }
  alignas(32) double lanes[4];
  _mm256_store_pd(lanes, m);
  for (const double l : lanes) out.max_disp2 = l > out.max_disp2 ? l : out.max_disp2;
  scan_rest(b, count, x, x_build, slot, fr, first, near, out);
  return out;
}

// Four entries at a time, lane by lane touching_one's operations in its order; NGE_UQ is
// !(a >= b), true for a NaN as the baseline's negated compare.
[[gnu::target("avx2")]] std::size_t touching_avx2(std::size_t count, const std::int32_t* reach, const std::int32_t* states,
                                                  const double* x, double contact2, std::int32_t* touching) {
  const __m256d c2 = _mm256_set1_pd(contact2);
  std::size_t n = 0, e = 0;
  for (; e + 4 <= count; e += 4) {
    const std::int32_t* pr = reach + 3 * e;
    const double* p0 = x + 3 * static_cast<std::ptrdiff_t>(pr[0]);
    const double* p1 = x + 3 * static_cast<std::ptrdiff_t>(pr[3]);
    const double* p2 = x + 3 * static_cast<std::ptrdiff_t>(pr[6]);
    const double* p3 = x + 3 * static_cast<std::ptrdiff_t>(pr[9]);
    const double* q0 = x + 3 * static_cast<std::ptrdiff_t>(pr[1]);
    const double* q1 = x + 3 * static_cast<std::ptrdiff_t>(pr[4]);
    const double* q2 = x + 3 * static_cast<std::ptrdiff_t>(pr[7]);
    const double* q3 = x + 3 * static_cast<std::ptrdiff_t>(pr[10]);
    const __m256d d0 = _mm256_sub_pd(_mm256_set_pd(p3[0], p2[0], p1[0], p0[0]), _mm256_set_pd(q3[0], q2[0], q1[0], q0[0]));
    const __m256d d1 = _mm256_sub_pd(_mm256_set_pd(p3[1], p2[1], p1[1], p0[1]), _mm256_set_pd(q3[1], q2[1], q1[1], q0[1]));
    const __m256d d2 = _mm256_sub_pd(_mm256_set_pd(p3[2], p2[2], p1[2], p0[2]), _mm256_set_pd(q3[2], q2[2], q1[2], q0[2]));
    const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(d0, d0), _mm256_mul_pd(d1, d1)), _mm256_mul_pd(d2, d2));
    const int near_bits = _mm256_movemask_pd(_mm256_cmp_pd(r2, c2, _CMP_NGE_UQ));
    for (int j = 0; j < 4; ++j) {
      const std::int32_t k = pr[3 * j + 2];
      touching[n] = k;
      n += ((near_bits >> j) & 1) | (states[3 * static_cast<std::ptrdiff_t>(k)] >= 0);
    }
  }
  return touching_rest(e, count, reach, states, x, contact2, touching, n);
}
#endif

bool use_avx2(LoopCopy copy) { return millsim::use_avx2(copy, "soft engine loops"); }

KickFn pick_kick(bool avx2, bool pending_kick, bool friction) {
#if MILLSIM_HAS_AVX2_COPY
  if (avx2) {
    if (pending_kick) return friction ? kick_avx2<true, true> : kick_avx2<true, false>;
    return friction ? kick_avx2<false, true> : kick_avx2<false, false>;
  }
#else
  (void)avx2;
#endif
  if (pending_kick) return friction ? kick_baseline<true, true> : kick_baseline<true, false>;
  return friction ? kick_baseline<false, true> : kick_baseline<false, false>;
}

ScanFn pick_scan(bool avx2) {
#if MILLSIM_HAS_AVX2_COPY
  if (avx2) return scan_avx2;
#else
  (void)avx2;
#endif
  return scan_baseline;
}

TouchFn pick_touching(bool avx2) {
#if MILLSIM_HAS_AVX2_COPY
  if (avx2) return touching_avx2;
#else
  (void)avx2;
#endif
  return touching_baseline;
}

}  // namespace

void kick_and_drift(std::size_t count3, double* x, double* v, double* f, double* w, double* tq, double dt, double kick_v,
                    double kick_w, const Vec3& g_h, bool pending_kick, bool friction, LoopCopy copy) {
  if (count3 == 0) return;  // the arrays may be null then (GCC turns the zeroing into memset, which may not take null)
  const double g3[3] = {g_h.x(), g_h.y(), g_h.z()};
  pick_kick(use_avx2(copy), pending_kick, friction)(count3, x, v, f, w, tq, dt, kick_v, kick_w, g3);
}

DriftScan scan_drifted(std::size_t count, const double* x, const double* x_build, const std::int32_t* wall_slots,
                       const Vec3& centre, const Vec3& axis, double side_free, double cap_free, std::int32_t first,
                       std::int32_t* near_wall, LoopCopy copy) {
  const ScanFrame fr{{centre.x(), centre.y(), centre.z()}, {axis.x(), axis.y(), axis.z()}, side_free, cap_free};
  return pick_scan(use_avx2(copy))(count, x, x_build, wall_slots, fr, first, near_wall);
}

std::size_t pairs_touching(std::size_t count, const std::int32_t* reach, const std::int32_t* states, const double* x,
                           double contact, std::int32_t* touching, LoopCopy copy) {
  return pick_touching(use_avx2(copy))(count, reach, states, x, contact * contact, touching);
}

}  // namespace millsim::soft

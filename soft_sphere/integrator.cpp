#include "soft_sphere/integrator.hpp"

#include "core/cavity.hpp"

#include <array>
#include <bit>
#include <cstddef>

#if MILLSIM_HAS_AVX2_COPY
#include "soft_sphere/kernels_avx2.hpp"

#include <immintrin.h>
#endif

namespace millsim::soft {

namespace {

// One coordinate's kick, for kick_and_drift and for the pending kick alone (half_kick): one
// expression of the kick for both, so they give the same bits.
// The spin's kick has no gravity term (an added +0.0 would turn a -0.0 spin into +0.0).
[[gnu::always_inline]] inline void kick_one(double& v, double f, double kick_v, double g) { v += kick_v * f + g; }
[[gnu::always_inline]] inline void kick_one(double& w, double tq, double kick_w) { w += kick_w * tq; }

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
    if constexpr (kPendingKick) kick_one(v[k], f[k], kick_v, g);
    kick_one(v[k], f[k], kick_v, g);
    x[k] += dt * v[k];
    f[k] = 0;
    if constexpr (kFriction) {
      if constexpr (kPendingKick) kick_one(w[k], tq[k], kick_w);
      kick_one(w[k], tq[k], kick_w);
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

/// The scan's constants: the vial at the step's end, the free room, the bound on the squared
/// displacement since the pairs within reach were listed.
struct ScanFrame {
  double c[3], a[3], side_free, cap_free, list_bound2;
};

// One ball's squared displacement into max_disp2 (a plain compare: std::fmax is a libm call),
// for scan_one and max_displacement2.
inline void displacement_one(const double* p, const double* q, double& max_disp2) {
  const double e0 = p[0] - q[0], e1 = p[1] - q[1], e2 = p[2] - q[2];
  const double disp2 = (e0 * e0 + e1 * e1) + e2 * e2;
  max_disp2 = disp2 > max_disp2 ? disp2 : max_disp2;
}

// One ball of the scan (the baseline, and the AVX2 copy's last balls): its squared displacement
// since the build (kBuild) and since the listing, and whether it needs the wall stage. A free
// slot is -1 (sign bit set): the three ANDed are >= 0 when any holds a contact.
template <bool kBuild>
inline bool scan_one(const double* p, const double* q, const double* l, const std::int32_t* slot, const ScanFrame& fr,
                     DriftScan& out) {
  if constexpr (kBuild) displacement_one(p, q, out.max_disp2);
  const double l0 = p[0] - l[0], l1 = p[1] - l[1], l2 = p[2] - l[2];
  out.beyond |= !((l0 * l0 + l1 * l1) + l2 * l2 <= fr.list_bound2);
  const bool contact = (slot[0] & slot[1] & slot[2]) >= 0;
  return contact | !clear_of_walls(p[0] - fr.c[0], p[1] - fr.c[1], p[2] - fr.c[2], fr.a[0], fr.a[1], fr.a[2], fr.side_free,
                                   fr.cap_free);
}

/// Balls [from, count) one by one, continuing `out` (the list appended without a branch).
template <bool kBuild>
inline void scan_rest(std::size_t from, std::size_t count, const double* x, const double* x_build, const double* x_list,
                      const std::int32_t* slot, const ScanFrame& fr, std::int32_t first, std::int32_t* near, DriftScan& out) {
  for (std::size_t b = from; b < count; ++b) {
    near[out.near] = first + static_cast<std::int32_t>(b);
    out.near += scan_one<kBuild>(x + 3 * b, kBuild ? x_build + 3 * b : nullptr, x_list + 3 * b, slot + 3 * b, fr, out);
  }
}

template <bool kBuild>
DriftScan scan_baseline(std::size_t count, const double* x, const double* x_build, const double* x_list,
                        const std::int32_t* slot, const ScanFrame& fr, std::int32_t first, std::int32_t* near) {
  DriftScan out;
  scan_rest<kBuild>(0, count, x, x_build, x_list, slot, fr, first, near, out);
  return out;
}

using ScanFn = DriftScan (*)(std::size_t, const double*, const double*, const double*, const std::int32_t*, const ScanFrame&,
                             std::int32_t, std::int32_t*);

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
template <bool kBuild>
[[gnu::target("avx2")]] DriftScan scan_avx2(std::size_t count, const double* x, const double* x_build,
                                            const double* x_list, const std::int32_t* slot, const ScanFrame& fr,
                                            std::int32_t first, std::int32_t* near) {
  const __m256d c0 = _mm256_set1_pd(fr.c[0]), c1 = _mm256_set1_pd(fr.c[1]), c2 = _mm256_set1_pd(fr.c[2]);
  const __m256d a0 = _mm256_set1_pd(fr.a[0]), a1 = _mm256_set1_pd(fr.a[1]), a2 = _mm256_set1_pd(fr.a[2]);
  const __m256d cap = _mm256_set1_pd(fr.cap_free), side2 = _mm256_set1_pd(fr.side_free * fr.side_free);
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m256d list_bound2 = _mm256_set1_pd(fr.list_bound2);
  __m256d m = _mm256_setzero_pd(), beyond = _mm256_setzero_pd();
  DriftScan out;
  std::size_t b = 0;
  for (; b + 4 <= count; b += 4) {
    __m256d X, Y, Z;
    coordinates_of_four(x + 3 * b, X, Y, Z);
    if constexpr (kBuild) {
      __m256d QX, QY, QZ;
      coordinates_of_four(x_build + 3 * b, QX, QY, QZ);
      const __m256d e0 = _mm256_sub_pd(X, QX), e1 = _mm256_sub_pd(Y, QY), e2 = _mm256_sub_pd(Z, QZ);
      const __m256d disp2 =
          _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(e0, e0), _mm256_mul_pd(e1, e1)), _mm256_mul_pd(e2, e2));
      m = _mm256_max_pd(disp2, m);
    }
    __m256d LX, LY, LZ;
    coordinates_of_four(x_list + 3 * b, LX, LY, LZ);
    const __m256d l0 = _mm256_sub_pd(X, LX), l1 = _mm256_sub_pd(Y, LY), l2 = _mm256_sub_pd(Z, LZ);
    const __m256d moved2 =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(l0, l0), _mm256_mul_pd(l1, l1)), _mm256_mul_pd(l2, l2));
    beyond = _mm256_or_pd(beyond, _mm256_cmp_pd(moved2, list_bound2, _CMP_NLE_UQ));  // !(moved2 <= bound), NaN too
    const __m256d dx = _mm256_sub_pd(X, c0), dy = _mm256_sub_pd(Y, c1), dz = _mm256_sub_pd(Z, c2);
    const __m256d xi = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, a0), _mm256_mul_pd(dy, a1)), _mm256_mul_pd(dz, a2));
    const __m256d d2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    const __m256d clear = _mm256_and_pd(_mm256_cmp_pd(_mm256_andnot_pd(sign, xi), cap, _CMP_LE_OQ),
                                        _mm256_cmp_pd(_mm256_sub_pd(d2, _mm256_mul_pd(xi, xi)), side2, _CMP_LE_OQ));
    const int clear_bits = _mm256_movemask_pd(clear);
    const std::int32_t* s = slot + 3 * b;
    const int contact_bits = ((s[0] & s[1] & s[2]) >= 0) | (((s[3] & s[4] & s[5]) >= 0) << 1) |
                             (((s[6] & s[7] & s[8]) >= 0) << 2) | (((s[9] & s[10] & s[11]) >= 0) << 3);
    const int listed = contact_bits | (~clear_bits & 0xf);
    const __m128i balls = _mm_add_epi32(_mm_set1_epi32(first + static_cast<std::int32_t>(b)), _mm_setr_epi32(0, 1, 2, 3));
    out.near += store_listed(near + out.near, balls, listed);
  }
  alignas(32) double lanes[4];
  _mm256_store_pd(lanes, m);
  for (const double l : lanes) out.max_disp2 = l > out.max_disp2 ? l : out.max_disp2;
  out.beyond = _mm256_movemask_pd(beyond) != 0;
  scan_rest<kBuild>(b, count, x, x_build, x_list, slot, fr, first, near, out);
  return out;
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

ScanFn pick_scan(bool avx2, bool build) {
#if MILLSIM_HAS_AVX2_COPY
  if (avx2) return build ? scan_avx2<true> : scan_avx2<false>;
#else
  (void)avx2;
#endif
  return build ? scan_baseline<true> : scan_baseline<false>;
}

}  // namespace

void kick_and_drift(std::size_t count3, double* x, double* v, double* f, double* w, double* tq, double dt, double kick_v,
                    double kick_w, const Vec3& g_h, bool pending_kick, bool friction, LoopCopy copy) {
  if (count3 == 0) return;  // the arrays may be null then (GCC turns the zeroing into memset, which may not take null)
  const double g3[3] = {g_h.x(), g_h.y(), g_h.z()};
  pick_kick(use_avx2(copy), pending_kick, friction)(count3, x, v, f, w, tq, dt, kick_v, kick_w, g3);
}

void half_kick(std::size_t count3, double* v, const double* f, double* w, const double* tq, double kick_v, double kick_w,
               const Vec3& g_h, bool friction) {
  const double g3[3] = {g_h.x(), g_h.y(), g_h.z()};
  for (std::size_t k = 0; k < count3; ++k) {
    kick_one(v[k], f[k], kick_v, g3[k % 3]);
    if (friction) kick_one(w[k], tq[k], kick_w);
  }
}

DriftScan scan_drifted(std::size_t count, const double* x, const double* x_build, const double* x_list, double list_bound2,
                       const std::int32_t* wall_slots, const Vec3& centre, const Vec3& axis, double side_free,
                       double cap_free, std::int32_t first, std::int32_t* near_wall, LoopCopy copy) {
  const ScanFrame fr{{centre.x(), centre.y(), centre.z()}, {axis.x(), axis.y(), axis.z()}, side_free, cap_free, list_bound2};
  return pick_scan(use_avx2(copy), x_build != nullptr)(count, x, x_build, x_list, wall_slots, fr, first, near_wall);
}

double max_displacement2(std::size_t count, const double* x, const double* x_build) {
  double max_disp2 = 0;
  for (std::size_t b = 0; b < count; ++b) displacement_one(x + 3 * b, x_build + 3 * b, max_disp2);
  return max_disp2;
}

}  // namespace millsim::soft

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

using ScanFn = DriftScan (*)(std::size_t, const double*, const double*, const double*, const std::int32_t*, const ScanFrame&,
                             std::int32_t, std::int32_t*);

// Pairs [begin, count) of pair_normals (the baseline, and the AVX2 copy's last pairs).
void normals_rest(std::size_t begin, std::size_t count, const std::int32_t* touching, const std::int32_t* pairs,
                  const double* x, double* dist, double* const* n) {
  for (std::size_t e = begin; e < count; ++e) {
    const std::int32_t* p = pairs + 3 * static_cast<std::ptrdiff_t>(touching[e]);
    const double* a = x + 3 * static_cast<std::ptrdiff_t>(p[0]);
    const double* b = x + 3 * static_cast<std::ptrdiff_t>(p[1]);
    const Vec3 d = Vec3(a[0], a[1], a[2]) - Vec3(b[0], b[1], b[2]);
    const double r = std::sqrt(d.squaredNorm());
    const Vec3 u = d / r;
    dist[e] = r, n[0][e] = u[0], n[1][e] = u[1], n[2][e] = u[2];
  }
}

using NormalsFn = void (*)(std::size_t, const std::int32_t*, const std::int32_t*, const double*, double*, double* const*);

// Entries [begin, count) of a batch by tangential_update itself (the baseline, other laws,
// and the AVX2 copy's last entries).
void springs_rest(std::size_t begin, std::size_t count, TangentialSpring* const* spring, const double* const* n,
                  const double* const* ds, const double* normal, const TangentialLaw& law, double* work) {
  for (std::size_t e = begin; e < count; ++e)
    work[e] = tangential_update(*spring[e], Vec3(n[0][e], n[1][e], n[2][e]), Vec3(ds[0][e], ds[1][e], ds[2][e]), normal[e],
                                law);
}

using SpringsFn = void (*)(std::size_t, TangentialSpring* const*, const double* const*, const double* const*, const double*,
                           const TangentialLaw&, double*);

#if MILLSIM_HAS_AVX2_COPY
template <bool kPendingKick, bool kFriction>
[[gnu::target("avx2")]] void kick_avx2(std::size_t count3, double* __restrict x, double* __restrict v,
                                       double* __restrict f, double* __restrict w, double* __restrict tq, double dt,
                                       double kick_v, double kick_w, const double* g3) {
  kick_loop<kPendingKick, kFriction>(count3, x, v, f, w, tq, dt, kick_v, kick_w, g3);
}

// Four balls' coordinates (12 doubles, x y z x y z ...) as the vectors of their x, y and z:
// three loads and six shuffles where lane-by-lane sets take twelve loads and nine inserts.
[[gnu::target("avx2")]] inline void coordinates_of_four(const double* a, __m256d& x, __m256d& y, __m256d& z) {
  const __m256d v0 = _mm256_loadu_pd(a), v1 = _mm256_loadu_pd(a + 4), v2 = _mm256_loadu_pd(a + 8);
  const __m256d t0 = _mm256_permute2f128_pd(v0, v1, 0x30);  // a0 a1 | a6 a7
  const __m256d t1 = _mm256_permute2f128_pd(v0, v2, 0x21);  // a2 a3 | a8 a9
  const __m256d t2 = _mm256_permute2f128_pd(v1, v2, 0x30);  // a4 a5 | a10 a11
  x = _mm256_blend_pd(t0, t1, 0b1010);                      // a0 a3 a6 a9
  y = _mm256_shuffle_pd(t0, t2, 0b0101);                    // a1 a4 a7 a10
  z = _mm256_blend_pd(t1, t2, 0b1010);                      // a2 a5 a8 a11
}

// The offsets a[l] - b[l] of four pairs of balls (3 coordinates each, anywhere in memory) as the
// vectors of their x, y and z: x and y by 128-bit loads (two pairs per 256-bit register, then
// unpacked), z lane by lane; fewer loads and inserts than twelve lane-by-lane sets.
[[gnu::target("avx2")]] inline void offsets_of_four(const double* const* a, const double* const* b, __m256d& x,
                                                    __m256d& y, __m256d& z) {
  __m128d xy[4];
  for (int l = 0; l < 4; ++l) xy[l] = _mm_sub_pd(_mm_loadu_pd(a[l]), _mm_loadu_pd(b[l]));
  const __m256d even = _mm256_set_m128d(xy[2], xy[0]), odd = _mm256_set_m128d(xy[3], xy[1]);
  x = _mm256_unpacklo_pd(even, odd);
  y = _mm256_unpackhi_pd(even, odd);
  z = _mm256_sub_pd(_mm256_set_pd(a[3][2], a[2][2], a[1][2], a[0][2]), _mm256_set_pd(b[3][2], b[2][2], b[1][2], b[0][2]));
}

// The lanes of `values` whose bit is set in `listed` (4 bits), in lane order, stored from `out`
// on; returns how many. Four int32 are written whatever the count: the callers' lists have room
// for an entry per item, and the items so far fill at least as many as are listed.
[[gnu::target("avx2")]] inline std::size_t store_listed(std::int32_t* out, __m128i values, int listed) {
  // For each 4-bit mask, the bytes of its set lanes moved to the front (PSHUFB's control).
  static constexpr auto kControl = [] {
    std::array<std::array<std::int8_t, 16>, 16> c{};
    for (int m = 0; m < 16; ++m) {
      int at = 0;
      for (int lane = 0; lane < 4; ++lane)
        if ((m >> lane) & 1) {
          for (int byte = 0; byte < 4; ++byte) c[m][4 * at + byte] = static_cast<std::int8_t>(4 * lane + byte);
          ++at;
        }
      for (int rest = 4 * at; rest < 16; ++rest) c[m][rest] = -128;  // zero
    }
    return c;
  }();
  const __m128i control = _mm_loadu_si128(reinterpret_cast<const __m128i*>(kControl[listed].data()));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm_shuffle_epi8(values, control));
  return static_cast<std::size_t>(std::popcount(static_cast<unsigned>(listed)));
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

// Four entries at a time, lane by lane touching_one's operations in its order; NGE_UQ is
// !(a >= b), true for a NaN as the baseline's negated compare.
[[gnu::target("avx2")]] std::size_t touching_avx2(std::size_t count, const std::int32_t* reach, const std::int32_t* states,
                                                  const double* x, double contact2, std::int32_t* touching) {
  const __m256d c2 = _mm256_set1_pd(contact2);
  std::size_t n = 0, e = 0;
  for (; e + 4 <= count; e += 4) {
    const std::int32_t* pr = reach + 3 * e;
    const double* p[4];
    const double* q[4];
    for (int l = 0; l < 4; ++l) {
      p[l] = x + 3 * static_cast<std::ptrdiff_t>(pr[3 * l]);
      q[l] = x + 3 * static_cast<std::ptrdiff_t>(pr[3 * l + 1]);
    }
    __m256d d0, d1, d2;
    offsets_of_four(p, q, d0, d1, d2);
    const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(d0, d0), _mm256_mul_pd(d1, d1)), _mm256_mul_pd(d2, d2));
    const int near_bits = _mm256_movemask_pd(_mm256_cmp_pd(r2, c2, _CMP_NGE_UQ));
    const std::int32_t k0 = pr[2], k1 = pr[5], k2 = pr[8], k3 = pr[11];
    auto held = [states](std::int32_t k) { return states[3 * static_cast<std::ptrdiff_t>(k)] >= 0; };
    const int listed = near_bits | held(k0) | (held(k1) << 1) | (held(k2) << 2) | (held(k3) << 3);
    n += store_listed(touching + n, _mm_setr_epi32(k0, k1, k2, k3), listed);
  }
  return touching_rest(e, count, reach, states, x, contact2, touching, n);
}


[[gnu::target("avx2")]] void normals_avx2(std::size_t count, const std::int32_t* touching, const std::int32_t* pairs,
                                          const double* x, double* dist, double* const* n) {
  std::size_t e = 0;
  for (; e + 4 <= count; e += 4) {
    const double* a[4];
    const double* b[4];
    for (int l = 0; l < 4; ++l) {
      const std::int32_t* p = pairs + 3 * static_cast<std::ptrdiff_t>(touching[e + static_cast<std::size_t>(l)]);
      a[l] = x + 3 * static_cast<std::ptrdiff_t>(p[0]);
      b[l] = x + 3 * static_cast<std::ptrdiff_t>(p[1]);
    }
    __m256d dx, dy, dz;
    offsets_of_four(a, b, dx, dy, dz);
    const __m256d r = _mm256_sqrt_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz)));
    _mm256_storeu_pd(dist + e, r);
    _mm256_storeu_pd(n[0] + e, _mm256_div_pd(dx, r));
    _mm256_storeu_pd(n[1] + e, _mm256_div_pd(dy, r));
    _mm256_storeu_pd(n[2] + e, _mm256_div_pd(dz, r));
  }
  normals_rest(e, count, touching, pairs, x, dist, n);
}

[[gnu::target("avx2")]] void springs_avx2(std::size_t count, TangentialSpring* const* spring, const double* const* n,
                                          const double* const* ds, const double* normal, const TangentialLaw& law,
                                          double* work) {
  std::size_t e = 0;
  for (; e + 4 <= count; e += 4) {
    const __m256d n4[3] = {_mm256_loadu_pd(n[0] + e), _mm256_loadu_pd(n[1] + e), _mm256_loadu_pd(n[2] + e)};
    const __m256d ds4[3] = {_mm256_loadu_pd(ds[0] + e), _mm256_loadu_pd(ds[1] + e), _mm256_loadu_pd(ds[2] + e)};
    v4::walton_four(spring + e, n4, ds4, _mm256_loadu_pd(normal + e), law.mu, law.kt0, work + e);
  }
  springs_rest(e, count, spring, n, ds, normal, law, work);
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

TouchFn pick_touching(bool avx2) {
#if MILLSIM_HAS_AVX2_COPY
  if (avx2) return touching_avx2;
#else
  (void)avx2;
#endif
  return touching_baseline;
}

NormalsFn pick_normals(bool avx2) {
#if MILLSIM_HAS_AVX2_COPY
  if (avx2) return normals_avx2;
#else
  (void)avx2;
#endif
  return [](std::size_t count, const std::int32_t* touching, const std::int32_t* pairs, const double* x, double* dist,
            double* const* n) { normals_rest(0, count, touching, pairs, x, dist, n); };
}

SpringsFn pick_springs(bool avx2, const TangentialLaw& law) {
#if MILLSIM_HAS_AVX2_COPY
  if (avx2 && law.walton && law.gamma == 1.0 / 3.0) return springs_avx2;
#else
  (void)avx2;
#endif
  (void)law;
  return [](std::size_t count, TangentialSpring* const* spring, const double* const* n, const double* const* ds,
            const double* normal, const TangentialLaw& l, double* work) { springs_rest(0, count, spring, n, ds, normal, l, work); };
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

std::size_t pairs_touching(std::size_t count, const std::int32_t* reach, const std::int32_t* states, const double* x,
                           double contact, std::int32_t* touching, LoopCopy copy) {
  return pick_touching(use_avx2(copy))(count, reach, states, x, contact * contact, touching);
}

void pair_normals(std::size_t count, const std::int32_t* touching, const std::int32_t* pairs, const double* x, double* dist,
                  double* const* n, LoopCopy copy) {
  pick_normals(use_avx2(copy))(count, touching, pairs, x, dist, n);
}

void update_springs(TangentialBatch& batch, const TangentialLaw& law, LoopCopy copy) {
  const bool avx2 = use_avx2(copy);  // checked for an empty batch too
  if (batch.size_ == 0) return;
  const double* n[3] = {batch.n_[0].data(), batch.n_[1].data(), batch.n_[2].data()};
  const double* ds[3] = {batch.ds_[0].data(), batch.ds_[1].data(), batch.ds_[2].data()};
  pick_springs(avx2, law)(batch.size_, batch.spring_.data(), n, ds, batch.normal_.data(), law, batch.work_.data());
}

}  // namespace millsim::soft

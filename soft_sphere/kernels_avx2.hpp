#pragma once
// The soft engine's AVX2 kernels that mirror a scalar one of contact_law.hpp lane by lane:
// cube_root and Walton's tangential step for four contacts, and the loads and stores of four
// balls the AVX2 sweeps share. Here, beside nothing else, so that a test can hold each kernel
// against its scalar twin (tests/soft_sphere/test_kernels_avx2.cpp); the sweeps call them where
// the CPU has AVX2 (integrator.cpp, pair_kernels.cpp).
#include "soft_sphere/contact_law.hpp"

#include <immintrin.h>

#include <cstdint>

namespace millsim::soft {
// Internal to each file that includes it, as a file's own helpers are: so the integrator's hot
// loops compile as when these lived in integrator.cpp. With external linkage the 924-ball bench
// cell took 5.6 ns per ball-step against 5.1 (pinned, three runs each).
namespace {

// Walton's tangential step (tangential_update) for four contacts, lane by lane the same
// operations in the same order; its branches are selects (a factor of exactly one, or the
// value kept). Eigen sums a Vec3's dot product as (x + y) + z, as dot3 does.
namespace v4 {
using V = __m256d;
[[gnu::target("avx2")]] inline V add(V a, V b) { return _mm256_add_pd(a, b); }
[[gnu::target("avx2")]] inline V sub(V a, V b) { return _mm256_sub_pd(a, b); }
[[gnu::target("avx2")]] inline V mul(V a, V b) { return _mm256_mul_pd(a, b); }
[[gnu::target("avx2")]] inline V div(V a, V b) { return _mm256_div_pd(a, b); }
[[gnu::target("avx2")]] inline V set1(double a) { return _mm256_set1_pd(a); }
/// where mask: yes, else no
[[gnu::target("avx2")]] inline V pick(V mask, V yes, V no) { return _mm256_blendv_pd(no, yes, mask); }
[[gnu::target("avx2")]] inline V dot3(const V* a, const V* b) {
  return add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]));
}
/// The rows of a 4 x 4 block as its columns (and back: the same operation).
[[gnu::target("avx2")]] inline void transpose(V& r0, V& r1, V& r2, V& r3) {
  const V t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const V t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  r0 = _mm256_permute2f128_pd(t0, t2, 0x20), r1 = _mm256_permute2f128_pd(t1, t3, 0x20);
  r2 = _mm256_permute2f128_pd(t0, t2, 0x31), r3 = _mm256_permute2f128_pd(t1, t3, 0x31);
}

/// cube_root (contact_law.hpp), lane by lane.
[[gnu::target("avx2")]] inline V cube_root(V a) {
  const __m256i sign_bit = _mm256_set1_epi64x(static_cast<long long>(0x8000000000000000ull));
  const __m256i bits_in = _mm256_castpd_si256(a);
  const __m256i sign = _mm256_and_si256(bits_in, sign_bit);
  const __m256i bits = _mm256_xor_si256(bits_in, sign);
  const __m256i zero_i = _mm256_setzero_si256();
  const __m256i biased_in = _mm256_srli_epi64(bits, 52);
  // NaN, inf and the zeros return a + a; their lanes below compute something finite, not taken
  const V special = _mm256_castsi256_pd(_mm256_or_si256(_mm256_cmpeq_epi64(biased_in, _mm256_set1_epi64x(0x7ff)),
                                                        _mm256_cmpeq_epi64(bits, zero_i)));
  const V subnormal = _mm256_castsi256_pd(_mm256_cmpeq_epi64(biased_in, zero_i));
  const V one = set1(1.0);
  const __m256i scaled = _mm256_castpd_si256(mul(_mm256_castsi256_pd(bits), pick(subnormal, set1(0x1p54), one)));
  const V scale_back = pick(subnormal, set1(0x1p-18), one);
  // e as a double: the biased exponent in the mantissa of 2^52, less 2^52 and the bias (exact)
  const __m256i magic = _mm256_set1_epi64x(0x4330000000000000ll);
  const V e = sub(sub(_mm256_castsi256_pd(_mm256_or_si256(_mm256_srli_epi64(scaled, 52), magic)), set1(0x1p52)), set1(1023.0));
  const V q = _mm256_floor_pd(div(e, set1(3.0)));  // floor(e / 3): a quotient of integers is exact or not near one
  const V r = sub(e, mul(set1(3.0), q));           // 0, 1 or 2, exactly
  const V r1 = _mm256_cmp_pd(r, one, _CMP_EQ_OQ), r2 = _mm256_cmp_pd(r, set1(2.0), _CMP_EQ_OQ);
  const V pow2 = pick(r2, set1(4.0), pick(r1, set1(2.0), one));
  const V cbrt_pow2 = pick(r2, set1(1.5874010519681994748), pick(r1, set1(1.2599210498948731648), one));
  const V m = _mm256_castsi256_pd(_mm256_or_si256(_mm256_and_si256(scaled, _mm256_set1_epi64x(0x000fffffffffffffll)),
                                                  _mm256_set1_epi64x(0x3ff0000000000000ll)));
  const V w = mul(m, pow2);
  V y = add(set1(0.47450222),
            mul(m, add(set1(0.83401109),
                       mul(m, add(set1(-0.46344042),
                                  mul(m, add(set1(0.19879982), mul(m, add(set1(-0.04903984), mul(m, set1(0.0051687)))))))))));
  y = mul(y, cbrt_pow2);
  const V y3 = mul(mul(y, y), y);
  y = add(y, div(mul(y, sub(w, y3)), add(mul(set1(2.0), y3), w)));
  // 2^q: q + 1023 in the mantissa of 2^52 (exact), shifted into the exponent
  const V two_q = _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_castpd_si256(add(q, set1(1023.0 + 0x1p52))), 52));
  y = mul(y, mul(two_q, scale_back));
  return pick(special, add(a, a), _mm256_castsi256_pd(_mm256_or_si256(_mm256_castpd_si256(y), sign)));
}

/// onto_plane (contact_law.hpp) for the vector v (3 coordinates, 4 lanes), normal n.
[[gnu::target("avx2")]] inline void onto_plane(V* v, const V* n) {
  const V len2 = dot3(v, v);
  const V along = dot3(v, n);
  V p[3];
  for (int c = 0; c < 3; ++c) p[c] = sub(v[c], mul(along, n[c]));
  const V p2 = dot3(p, p);
  const V scale = _mm256_sqrt_pd(div(len2, p2));
  const V zero = _mm256_setzero_pd();
  const V keep = _mm256_cmp_pd(len2, zero, _CMP_EQ_OQ), rotate = _mm256_cmp_pd(p2, zero, _CMP_GT_OQ);
  for (int c = 0; c < 3; ++c) v[c] = pick(keep, v[c], _mm256_and_pd(rotate, mul(p[c], scale)));
}

/// tangential_update for 4 G springs (walton, gamma = 1/3): G groups of four lanes, spring
/// 4 g + l in lane l of group g. Each step of the law is written for every group before the
/// next step, so the groups' chains of roots and divisions run side by side: Walton's step is
/// such a chain, and two groups written one after the other wait for each other (the first's
/// few hundred operations fill the CPU's window before the second's start), where side by
/// side they cost about one chain. n, ds: the groups' unit normals and slips; N: their normal
/// forces; work: 4 G values.
template <int G>
[[gnu::target("avx2")]] inline void walton_lanes(TangentialSpring* const* spring, const V (*n)[3], const V (*ds)[3], const V* N,
                                                 double mu, double kt0, double* work) {
  static_assert(sizeof(TangentialSpring) == 10 * sizeof(double) && offsetof(TangentialSpring, force) == 0 &&
                    offsetof(TangentialSpring, reversal) == 3 * sizeof(double) &&
                    offsetof(TangentialSpring, last_dir) == 6 * sizeof(double) &&
                    offsetof(TangentialSpring, normal_prev) == 9 * sizeof(double),
                "walton_lanes reads a spring as 10 consecutive doubles");
  double* s[G][4];
  V F[G][3], R[G][3], L[G][3], P[G];
  for (int g = 0; g < G; ++g) {
    for (int l = 0; l < 4; ++l) s[g][l] = spring[4 * g + l]->force.data();
    // The springs' 10 doubles (force, reversal, last_dir, normal_prev), lane l from spring l.
    V a0 = _mm256_loadu_pd(s[g][0]), a1 = _mm256_loadu_pd(s[g][1]), a2 = _mm256_loadu_pd(s[g][2]),
      a3 = _mm256_loadu_pd(s[g][3]);
    V b0 = _mm256_loadu_pd(s[g][0] + 4), b1 = _mm256_loadu_pd(s[g][1] + 4), b2 = _mm256_loadu_pd(s[g][2] + 4),
      b3 = _mm256_loadu_pd(s[g][3] + 4);
    transpose(a0, a1, a2, a3);
    transpose(b0, b1, b2, b3);
    const __m128d c0 = _mm_loadu_pd(s[g][0] + 8), c1 = _mm_loadu_pd(s[g][1] + 8), c2 = _mm_loadu_pd(s[g][2] + 8),
                  c3 = _mm_loadu_pd(s[g][3] + 8);
    F[g][0] = a0, F[g][1] = a1, F[g][2] = a2;
    R[g][0] = a3, R[g][1] = b0, R[g][2] = b1;
    L[g][0] = b2, L[g][1] = b3, L[g][2] = _mm256_set_m128d(_mm_unpacklo_pd(c2, c3), _mm_unpacklo_pd(c0, c1));
    P[g] = _mm256_set_m128d(_mm_unpackhi_pd(c2, c3), _mm_unpackhi_pd(c0, c1));
  }

  const V zero = _mm256_setzero_pd(), one = set1(1.0);
  V s_old[G][3];  // the force the balls felt over the step
  for (int g = 0; g < G; ++g)
    for (int c = 0; c < 3; ++c) s_old[g][c] = F[g][c];
  for (int g = 0; g < G; ++g) onto_plane(F[g], n[g]), onto_plane(R[g], n[g]);
  V limit[G], t[G][3], ds2[G], moved[G], R_new[G][3], x[G], k[G];
  for (int g = 0; g < G; ++g) {
    const V ratio = div(N[g], P[g]);
    const V had = _mm256_cmp_pd(P[g], zero, _CMP_GT_OQ);  // normal_prev > 0
    const V r_scale = pick(had, ratio, one);
    const V f_scale = pick(_mm256_and_pd(had, _mm256_cmp_pd(ratio, one, _CMP_LT_OQ)), ratio, one);
    for (int c = 0; c < 3; ++c) R[g][c] = mul(R[g][c], r_scale), F[g][c] = mul(F[g][c], f_scale);
  }
  for (int g = 0; g < G; ++g) {
    limit[g] = mul(set1(mu), N[g]);
    const V ds_n = dot3(ds[g], n[g]);
    for (int c = 0; c < 3; ++c) t[g][c] = sub(ds[g][c], mul(ds_n, n[g][c]));
    ds2[g] = dot3(t[g], t[g]);
    moved[g] = _mm256_cmp_pd(ds2[g], zero, _CMP_GT_OQ);  // ds2 > 0: the spring loads
    const V reversed = _mm256_cmp_pd(dot3(L[g], t[g]), zero, _CMP_LT_OQ);
    for (int c = 0; c < 3; ++c) R_new[g][c] = pick(reversed, F[g][c], R[g][c]);
  }
  for (int g = 0; g < G; ++g) {
    const V star_ds = dot3(R_new[g], t[g]);
    const V room_ds = sub(mul(limit[g], _mm256_sqrt_pd(ds2[g])), star_ds);
    x[g] = pick(_mm256_cmp_pd(room_ds, zero, _CMP_GT_OQ), div(sub(dot3(F[g], t[g]), star_ds), room_ds), one);
    x[g] = pick(_mm256_cmp_pd(x[g], zero, _CMP_LT_OQ), zero, pick(_mm256_cmp_pd(x[g], one, _CMP_GT_OQ), one, x[g]));
  }
  for (int g = 0; g < G; ++g) k[g] = mul(set1(kt0), cube_root(sub(one, x[g])));
  for (int g = 0; g < G; ++g)
    for (int c = 0; c < 3; ++c) {
      F[g][c] = pick(moved[g], add(F[g][c], mul(k[g], t[g][c])), F[g][c]);
      R[g][c] = pick(moved[g], R_new[g][c], R[g][c]);
      L[g][c] = pick(moved[g], t[g][c], L[g][c]);
    }
  for (int g = 0; g < G; ++g) {
    const V s2 = dot3(F[g], F[g]);
    const V cap = pick(_mm256_cmp_pd(s2, mul(limit[g], limit[g]), _CMP_GT_OQ), div(limit[g], _mm256_sqrt_pd(s2)), one);
    for (int c = 0; c < 3; ++c) F[g][c] = mul(F[g][c], cap);
  }
  for (int g = 0; g < G; ++g) {
    V sum[3];
    for (int c = 0; c < 3; ++c) sum[c] = add(s_old[g][c], F[g][c]);
    _mm256_storeu_pd(work + 4 * g, mul(set1(0.5), dot3(sum, t[g])));
  }

  // Back: the same transposes the other way, normal_prev = N.
  for (int g = 0; g < G; ++g) {
    V a0 = F[g][0], a1 = F[g][1], a2 = F[g][2], a3 = R[g][0];
    V b0 = R[g][1], b1 = R[g][2], b2 = L[g][0], b3 = L[g][1];
    transpose(a0, a1, a2, a3);
    transpose(b0, b1, b2, b3);
    const V A[4] = {a0, a1, a2, a3}, B[4] = {b0, b1, b2, b3};
    const __m128d l2_lo = _mm256_castpd256_pd128(L[g][2]), l2_hi = _mm256_extractf128_pd(L[g][2], 1);
    const __m128d p_lo = _mm256_castpd256_pd128(N[g]), p_hi = _mm256_extractf128_pd(N[g], 1);
    const __m128d C[4] = {_mm_unpacklo_pd(l2_lo, p_lo), _mm_unpackhi_pd(l2_lo, p_lo), _mm_unpacklo_pd(l2_hi, p_hi),
                          _mm_unpackhi_pd(l2_hi, p_hi)};
    for (int l = 0; l < 4; ++l) {
      _mm256_storeu_pd(s[g][l], A[l]);
      _mm256_storeu_pd(s[g][l] + 4, B[l]);
      _mm_storeu_pd(s[g][l] + 8, C[l]);
    }
  }
}
}  // namespace v4

// Loads and stores the sweeps share (the integrator's scan, the pair kernels' first pass and
// normals).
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

}  // namespace
}  // namespace millsim::soft

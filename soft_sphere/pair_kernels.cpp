#include "soft_sphere/pair_kernels.hpp"

#include <cmath>
#include <cstddef>

#if MILLSIM_HAS_AVX2_COPY
#include "soft_sphere/kernels_avx2.hpp"

#include <immintrin.h>
#endif

namespace millsim::soft {

namespace {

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

// Entries [e, e + 4) of a batch's normals, slips and normal forces as one group of lanes.
[[gnu::target("avx2")]] inline void group_of_four(std::size_t e, const double* const* n, const double* const* ds,
                                                  const double* normal, __m256d (&n4)[3], __m256d (&ds4)[3], __m256d& N4) {
  for (int c = 0; c < 3; ++c) n4[c] = _mm256_loadu_pd(n[c] + e), ds4[c] = _mm256_loadu_pd(ds[c] + e);
  N4 = _mm256_loadu_pd(normal + e);
}

// Eight springs at a time, two groups side by side (walton_lanes), and the last five to seven
// as eight, the lanes beyond them idle: in a pressed bed a step's batch holds five to eight
// springs, whose chains then overlap where a group and a scalar tail waited for each other.
// Four left take one group; one to three, tangential_update (three scalar chains overlap).
[[gnu::target("avx2")]] void springs_avx2(std::size_t count, TangentialSpring* const* spring, const double* const* n,
                                          const double* const* ds, const double* normal, const TangentialLaw& law,
                                          double* work) {
  std::size_t e = 0;
  __m256d n4[2][3], ds4[2][3], N4[2];
  for (; e + 8 <= count; e += 8) {
    group_of_four(e, n, ds, normal, n4[0], ds4[0], N4[0]);
    group_of_four(e + 4, n, ds, normal, n4[1], ds4[1], N4[1]);
    v4::walton_lanes<2>(spring + e, n4, ds4, N4, law.mu, law.kt0, work + e);
  }
  const std::size_t left = count - e;
  if (left >= 5) {
    // Lanes beyond the batch: zero normal, slip and force on an idle spring at rest, which
    // the law leaves at rest (no slip: no load; no normal force before: no scaling), read
    // with masked loads (nothing past the batch's entries is touched).
    TangentialSpring idle[3];
    TangentialSpring* group[8];
    for (std::size_t l = 0; l < 8; ++l) group[l] = l < left ? spring[e + l] : &idle[l - left];
    const __m256i real = _mm256_cmpgt_epi64(_mm256_set1_epi64x(static_cast<long long>(left - 4)), _mm256_setr_epi64x(0, 1, 2, 3));
    group_of_four(e, n, ds, normal, n4[0], ds4[0], N4[0]);
    for (int c = 0; c < 3; ++c)
      n4[1][c] = _mm256_maskload_pd(n[c] + e + 4, real), ds4[1][c] = _mm256_maskload_pd(ds[c] + e + 4, real);
    N4[1] = _mm256_maskload_pd(normal + e + 4, real);
    double w8[8];
    v4::walton_lanes<2>(group, n4, ds4, N4, law.mu, law.kt0, w8);
    for (std::size_t l = 0; l < left; ++l) work[e + l] = w8[l];
  } else if (left == 4) {
    group_of_four(e, n, ds, normal, n4[0], ds4[0], N4[0]);
    v4::walton_lanes<1>(spring + e, n4, ds4, N4, law.mu, law.kt0, work + e);
  } else {
    springs_rest(e, count, spring, n, ds, normal, law, work);
  }
}
#endif

bool pair_loops_avx2(LoopCopy copy) { return millsim::use_avx2(copy, "soft engine pair loops"); }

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

std::size_t pairs_touching(std::size_t count, const std::int32_t* reach, const std::int32_t* states, const double* x,
                           double contact, std::int32_t* touching, LoopCopy copy) {
  return pick_touching(pair_loops_avx2(copy))(count, reach, states, x, contact * contact, touching);
}

void pair_normals(std::size_t count, const std::int32_t* touching, const std::int32_t* pairs, const double* x, double* dist,
                  double* const* n, LoopCopy copy) {
  pick_normals(pair_loops_avx2(copy))(count, touching, pairs, x, dist, n);
}

void update_springs(TangentialBatch& batch, const TangentialLaw& law, LoopCopy copy) {
  const bool avx2 = pair_loops_avx2(copy);  // checked for an empty batch too
  if (batch.size_ == 0) return;
  const double* n[3] = {batch.n_[0].data(), batch.n_[1].data(), batch.n_[2].data()};
  const double* ds[3] = {batch.ds_[0].data(), batch.ds_[1].data(), batch.ds_[2].data()};
  pick_springs(avx2, law)(batch.size_, batch.spring_.data(), n, ds, batch.normal_.data(), law, batch.work_.data());
}

}  // namespace millsim::soft

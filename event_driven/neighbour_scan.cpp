#include "event_driven/neighbour_scan.hpp"

#if MILLSIM_HAS_AVX2_COPY
#include <immintrin.h>
#endif

namespace millsim::event {

namespace {

/// Neighbours [from, count) one by one, continuing `met` (appended without a branch: whether a
/// neighbour approaches is a coin toss). The baseline, and the AVX2 copy's last neighbours.
inline std::uint32_t meeting_rest(std::uint32_t from, std::uint32_t count, const std::uint32_t* near, const HotBall* hot,
                                  double t_now, const Vec3& x, const Vec3& v, const Vec3& g, double sigma, Meeting* out,
                                  std::uint32_t met) {
  for (std::uint32_t k = from; k < count; ++k) {
    const std::uint32_t j = near ? near[k] : k;
    const PairApproach p = PairApproach::of(x - hot[j].position(t_now, g), v - hot[j].velocity(t_now, g), sigma);
    out[met] = Meeting{p, j};
    met += p.meets();
  }
  return met;
}

std::uint32_t meeting_baseline(std::uint32_t count, const std::uint32_t* near, const HotBall* hot, double t_now, const Vec3& x,
                               const Vec3& v, const Vec3& g, double sigma, Meeting* out) {
  return meeting_rest(0, count, near, hot, t_now, x, v, g, sigma, out, 0);
}

using MeetingFn = std::uint32_t (*)(std::uint32_t, const std::uint32_t*, const HotBall*, double, const Vec3&, const Vec3&,
                                    const Vec3&, double, Meeting*);

#if MILLSIM_HAS_AVX2_COPY
// One axis of four neighbours' arcs at s = t_now - t0 (c = (0.5 s) s), and the ball's position
// and velocity relative to them: dx = x_a - ((x0 + s v0) + c g), dv = v_a - (v0 + s g).
[[gnu::target("avx2"), gnu::always_inline]] inline void relative_axis(int a, const HotBall& b0, const HotBall& b1,
                                                                      const HotBall& b2, const HotBall& b3, __m256d s,
                                                                      __m256d c, __m256d xa, __m256d va, __m256d ga,
                                                                      __m256d& dx, __m256d& dv) {
  const __m256d x0 = _mm256_set_pd(b3.x0[a], b2.x0[a], b1.x0[a], b0.x0[a]);
  const __m256d v0 = _mm256_set_pd(b3.v0[a], b2.v0[a], b1.v0[a], b0.v0[a]);
  const __m256d p = _mm256_add_pd(_mm256_add_pd(x0, _mm256_mul_pd(s, v0)), _mm256_mul_pd(c, ga));
  dx = _mm256_sub_pd(xa, p);
  dv = _mm256_sub_pd(va, _mm256_add_pd(v0, _mm256_mul_pd(s, ga)));
}

// Four neighbours at a time, lane by lane the baseline's operations in its order: the arc
// x0 + s v0 + ((0.5 s) s) g and v0 + s g with s = t_now - t0 (BallArc), the Vec3 sums as Eigen
// takes them (x and y first, then z), then PairApproach::of and meets(). The compares are
// ordered (false for a NaN), as the baseline's <, <= and >=.
[[gnu::target("avx2")]] std::uint32_t meeting_avx2(std::uint32_t count, const std::uint32_t* near, const HotBall* hot,
                                                   double t_now, const Vec3& x, const Vec3& v, const Vec3& g, double sigma,
                                                   Meeting* out) {
  const __m256d T = _mm256_set1_pd(t_now), half = _mm256_set1_pd(0.5), zero = _mm256_setzero_pd();
  const __m256d sigma2 = _mm256_set1_pd(sigma * sigma);
  const __m256d gx = _mm256_set1_pd(g.x()), gy = _mm256_set1_pd(g.y()), gz = _mm256_set1_pd(g.z());
  const __m256d xx = _mm256_set1_pd(x.x()), xy = _mm256_set1_pd(x.y()), xz = _mm256_set1_pd(x.z());
  const __m256d vx = _mm256_set1_pd(v.x()), vy = _mm256_set1_pd(v.y()), vz = _mm256_set1_pd(v.z());
  std::uint32_t met = 0, k = 0;
  for (; k + 4 <= count; k += 4) {
    std::uint32_t j[4];
    for (int l = 0; l < 4; ++l) j[l] = near ? near[k + static_cast<std::uint32_t>(l)] : k + static_cast<std::uint32_t>(l);
    const HotBall &b0 = hot[j[0]], &b1 = hot[j[1]], &b2 = hot[j[2]], &b3 = hot[j[3]];
    const __m256d s = _mm256_sub_pd(T, _mm256_set_pd(b3.t0, b2.t0, b1.t0, b0.t0));
    const __m256d c = _mm256_mul_pd(_mm256_mul_pd(half, s), s);
    __m256d dx0, dv0, dx1, dv1, dx2, dv2;
    relative_axis(0, b0, b1, b2, b3, s, c, xx, vx, gx, dx0, dv0);
    relative_axis(1, b0, b1, b2, b3, s, c, xy, vy, gy, dx1, dv1);
    relative_axis(2, b0, b1, b2, b3, s, c, xz, vz, gz, dx2, dv2);
    const __m256d B = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx0, dv0), _mm256_mul_pd(dx1, dv1)), _mm256_mul_pd(dx2, dv2));
    const __m256d C = _mm256_sub_pd(
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx0, dx0), _mm256_mul_pd(dx1, dx1)), _mm256_mul_pd(dx2, dx2)), sigma2);
    const __m256d A = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dv0, dv0), _mm256_mul_pd(dv1, dv1)), _mm256_mul_pd(dv2, dv2));
    const __m256d D = _mm256_sub_pd(_mm256_mul_pd(B, B), _mm256_mul_pd(A, C));
    const __m256d meets = _mm256_and_pd(_mm256_cmp_pd(B, zero, _CMP_LT_OQ),
                                        _mm256_or_pd(_mm256_cmp_pd(C, zero, _CMP_LE_OQ), _mm256_cmp_pd(D, zero, _CMP_GE_OQ)));
    const int bits = _mm256_movemask_pd(meets);
    alignas(32) double lb[4], lc[4], ld[4];
    _mm256_store_pd(lb, B);
    _mm256_store_pd(lc, C);
    _mm256_store_pd(ld, D);
    for (int l = 0; l < 4; ++l) {
      out[met] = Meeting{{lb[l], lc[l], ld[l]}, j[l]};
      met += static_cast<std::uint32_t>((bits >> l) & 1);
    }
  }
  return meeting_rest(k, count, near, hot, t_now, x, v, g, sigma, out, met);
}
#endif

MeetingFn pick_meeting(bool avx2) {
#if MILLSIM_HAS_AVX2_COPY
  if (avx2) return meeting_avx2;
#else
  (void)avx2;
#endif
  return meeting_baseline;
}

}  // namespace

std::uint32_t meeting_balls(std::uint32_t count, const std::uint32_t* near, const HotBall* hot, double t_now, const Vec3& x,
                            const Vec3& v, const Vec3& g, double sigma, Meeting* out, LoopCopy copy) {
  return pick_meeting(use_avx2(copy, "event engine scan"))(count, near, hot, t_now, x, v, g, sigma, out);
}

}  // namespace millsim::event

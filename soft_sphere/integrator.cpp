#include "soft_sphere/integrator.hpp"

#include <stdexcept>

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

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define MILLSIM_HAS_AVX2_COPY 1
template <bool kPendingKick, bool kFriction>
[[gnu::target("avx2")]] void kick_avx2(std::size_t count3, double* __restrict x, double* __restrict v,
                                       double* __restrict f, double* __restrict w, double* __restrict tq, double dt,
                                       double kick_v, double kick_w, const double* g3) {
  kick_loop<kPendingKick, kFriction>(count3, x, v, f, w, tq, dt, kick_v, kick_w, g3);
}
#else
#define MILLSIM_HAS_AVX2_COPY 0
#endif

KickFn pick(bool avx2, bool pending_kick, bool friction) {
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

}  // namespace

bool kick_avx2_available() {
#if MILLSIM_HAS_AVX2_COPY
  static const bool available = __builtin_cpu_supports("avx2");
  return available;
#else
  return false;
#endif
}

void kick_and_drift(std::size_t count3, double* x, double* v, double* f, double* w, double* tq, double dt, double kick_v,
                    double kick_w, const Vec3& g_h, bool pending_kick, bool friction, KickPath path) {
  if (path == KickPath::avx2 && !kick_avx2_available())
    throw std::invalid_argument("kick_and_drift: the AVX2 copy is not in this build or not supported by this CPU");
  const bool avx2 = path == KickPath::avx2 || (path == KickPath::automatic && kick_avx2_available());
  const double g3[3] = {g_h.x(), g_h.y(), g_h.z()};
  pick(avx2, pending_kick, friction)(count3, x, v, f, w, tq, dt, kick_v, kick_w, g3);
}

}  // namespace millsim::soft

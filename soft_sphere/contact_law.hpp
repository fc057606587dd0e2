#pragma once
// Walton-Braun contact law, docs/model.md §4.1 and §4.4: small pure functions a test can call with
// numbers. The engine loop only wires them together.
#include "core/scene.hpp"

#include <bit>
#include <cmath>
#include <cstdint>

namespace millsim::soft {

/// Cube root of a, within one unit in the last place of the exact root (a test checks it
/// against long double over the whole range of doubles); exact at 0 and at the cubes of powers
/// of two; NaN, inf and the sign as they are. Walton's stiffness (1 - x)^(1/3) takes one at every
/// contact and step, and glibc's cbrt spends about 135 instructions on it (two library calls to
/// split and rebuild the exponent); this is about 40 and one division.
/// |a| = m 2^e with m in [1, 2); e = 3q + r with r in {0, 1, 2}; then cbrt(a) = cbrt(m 2^r) 2^q,
/// the first factor from a polynomial in m (a Chebyshev fit of m^(1/3) on [1, 2), relative error
/// 1.6e-6) times 2^(r/3), refined by one Halley step on w = m 2^r (the error cubed: ~4e-18).
inline double cube_root(double a) {
  std::uint64_t bits = std::bit_cast<std::uint64_t>(a);
  const std::uint64_t sign = bits & 0x8000000000000000ull;
  bits ^= sign;
  int biased = static_cast<int>(bits >> 52);
  if (biased == 0x7ff || bits == 0) return a + a;  // NaN, inf, +0 and -0 as they are
  double scale_back = 1.0;
  if (biased == 0) {  // subnormal: times 2^54 (exact), and the root back by 2^-18
    bits = std::bit_cast<std::uint64_t>(std::bit_cast<double>(bits) * 0x1p54);
    biased = static_cast<int>(bits >> 52);
    scale_back = 0x1p-18;
  }
  const int e = biased - 1023;
  const int q = (e + 3069) / 3 - 1023;  // floor(e / 3): e + 3069 = e + 3 * 1023 >= 0
  const int r = e - 3 * q;
  static constexpr double kPow2[3] = {1.0, 2.0, 4.0};
  static constexpr double kCbrtPow2[3] = {1.0, 1.2599210498948731648, 1.5874010519681994748};  // 2^(r/3)
  const double m = std::bit_cast<double>((bits & 0x000fffffffffffffull) | 0x3ff0000000000000ull);
  const double w = m * kPow2[r];  // |a| = w 2^(3q), exactly
  double y = 0.47450222 + m * (0.83401109 + m * (-0.46344042 + m * (0.19879982 + m * (-0.04903984 + m * 0.0051687))));
  y *= kCbrtPow2[r];
  const double y3 = y * y * y;
  y += y * (w - y3) / (2.0 * y3 + w);  // Halley's step for y^3 = w, as a small correction
  y *= std::bit_cast<double>(static_cast<std::uint64_t>(q + 1023) << 52) * scale_back;  // 2^q, exact
  return sign ? -y : y;
}

class NormalLaw {
 public:
  NormalLaw() = default;
  /// k1: loading stiffness K1 [N/m]; k2: unloading/reloading stiffness K2 = K1/e^2 [N/m].
  NormalLaw(double k1, double k2) : k1_(k1), k2_(k2), unload_(1.0 - k1 / k2) {}
  double k1() const { return k1_; }  ///< loading stiffness K1 [N/m]
  double k2() const { return k2_; }  ///< unloading/reloading stiffness K2 [N/m]
  /// 1 - K1/K2 (= 1 - e^2), the share of the loading work the loop keeps: computed once with
  /// K1 and K2 (which cannot change after), not per contact and step (a division in the hot
  /// loop; the same bits either way).
  double unload() const { return unload_; }
  /// delta0 = delta_max (1 - K1/K2): where the unloading branch reaches zero force.
  double delta0(double delta_max) const { return delta_max * unload_; }

 private:
  double k1_ = 0, k2_ = 0, unload_ = 0;
};

/// Normal force of the partially latching spring (docs/model.md §4.1). Loading beyond the largest
/// overlap so far follows F = K1 delta and raises delta_max; below it the contact unloads and
/// reloads along F = K2 (delta - delta0). F >= 0. Convention for re-approach below delta0:
/// delta0 stays fixed (the history is kept until geometric separation, delta <= 0).
inline double normal_force(double delta, double& delta_max, const NormalLaw& law) {
  if (delta <= 0) return 0.0;
  if (delta >= delta_max) {
    delta_max = delta;
    return law.k1() * delta;
  }
  const double f = law.k2() * (delta - law.delta0(delta_max));
  return f > 0 ? f : 0.0;
}

/// Energy dissipated by the normal spring since first touch: the hysteresis loop's area,
/// 1/2 K1 delta_max^2 (1 - K1/K2); exact for the piecewise-linear law.
inline double normal_dissipated(double delta_max, const NormalLaw& law) {
  return 0.5 * law.k1() * delta_max * delta_max * law.unload();
}

/// Elastic energy held by the normal spring at overlap delta [J].
inline double normal_stored(double delta, double delta_max, const NormalLaw& law) {
  const double x = delta - law.delta0(delta_max);
  return x > 0 ? 0.5 * law.k2() * x * x : 0.0;
}

struct TangentialLaw {
  double kt0;      ///< initial tangential stiffness K_T0 [N/m]
  double mu;       ///< friction coefficient
  bool walton;     ///< true: Walton's incremental stiffness; false: linear spring, Coulomb cap
  double gamma = 1.0 / 3.0;
};

/// Tangential spring state carried per contact. The spring force S opposes the relative
/// tangential displacement: the force on ball i is -S.
struct TangentialSpring {
  Vec3 force = Vec3::Zero();      ///< S [N]
  Vec3 reversal = Vec3::Zero();   ///< S* : S at the last reversal of the slip direction [N]
  Vec3 last_dir = Vec3::Zero();   ///< the previous slip increment (tangential part) [m]; only its direction is read
  double normal_prev = 0.0;       ///< N at the previous update [N]
};

/// Rotate v onto the plane normal to unit n, keeping its length.
inline Vec3 onto_plane(const Vec3& v, const Vec3& n) {
  const double len2 = v.squaredNorm();
  if (len2 == 0) return v;
  Vec3 p = v - v.dot(n) * n;
  const double p2 = p.squaredNorm();
  return p2 > 0 ? Vec3(p * std::sqrt(len2 / p2)) : Vec3(Vec3::Zero());
}

/// One step of Walton's incremental friction (docs/model.md §4.4) for slip increment ds (tangential
/// relative displacement of i against j over the step) at normal force N.
/// In the frame of the slip direction t = ds/|ds|: K_T = K_T0 (1 - (S.t - S*.t)/(mu N - S*.t))^gamma,
/// which is Walton's loading formula when moving on and his unloading formula after a reversal
/// (S* is then set to the current S). S and S* scale with N when N falls, S* also when it
/// rises; |S| <= mu N (sliding beyond). Returns the work done on the spring this step
/// (trapezoid, 1/2 (S_old + S_new) . ds), which the engine books as tangential dissipation
/// once the contact ends. S_old is the force the balls felt over the step (the last step's
/// S_new), not S once turned into the new tangent plane and scaled with a falling N: the
/// velocity-Verlet kicks apply S_old and S_new, so this is the work the balls lose, and the
/// energy the scaling takes from the spring is booked as dissipated (work less what the spring
/// holds), which closes the ledger (docs/model.md §4.4). Booked after the scaling, the ledger
/// missed 0.8 % of the wall work in a dense bed at 40 steps per contact, halving with each
/// doubling of the steps.
inline double tangential_update(TangentialSpring& sp, const Vec3& n, const Vec3& ds, double N,
                                const TangentialLaw& law) {
  const Vec3 s_old = sp.force;  // the force the balls felt over the step
  sp.force = onto_plane(sp.force, n);
  sp.reversal = onto_plane(sp.reversal, n);
  if (sp.normal_prev > 0) {
    const double ratio = N / sp.normal_prev;
    sp.reversal *= ratio;
    if (ratio < 1) sp.force *= ratio;
  }
  sp.normal_prev = N;
  const double limit = law.mu * N;
  const Vec3 ds_t = ds - ds.dot(n) * n;  // only the tangential part of the slip loads the spring
  const double ds2 = ds_t.squaredNorm();
  if (ds2 > 0) {
    double k = law.kt0;
    if (law.walton) {
      // With t = ds_t / |ds_t|: S.t - S*.t = (S - S*).ds_t / |ds_t| and mu N - S*.t = (mu N |ds_t| -
      // S*.ds_t) / |ds_t|, so x = (S.ds_t - S*.ds_t) / (mu N |ds_t| - S*.ds_t): one division where
      // t took three and x one more, on the chain each contact waits for. The reversal test
      // needs only the sign of last_dir.t, so last_dir keeps ds_t as it is.
      if (sp.last_dir.dot(ds_t) < 0) sp.reversal = sp.force;  // the slip reversed
      sp.last_dir = ds_t;
      const double star_ds = sp.reversal.dot(ds_t);
      const double room_ds = limit * std::sqrt(ds2) - star_ds;
      double x = room_ds > 0 ? (sp.force.dot(ds_t) - star_ds) / room_ds : 1.0;
      x = x < 0 ? 0 : (x > 1 ? 1 : x);
      k = law.kt0 * (law.gamma == 1.0 / 3.0 ? cube_root(1.0 - x) : std::pow(1.0 - x, law.gamma));
    }
    sp.force += k * ds_t;
  }
  const double s2 = sp.force.squaredNorm();
  if (s2 > limit * limit) sp.force *= limit / std::sqrt(s2);  // sliding: |T| <= mu N
  return 0.5 * (s_old + sp.force).dot(ds_t);
}

/// Elastic energy held by the tangential spring, 1/2 |S|^2 / K_T0 (exact for the linear
/// spring, a close estimate for Walton's softened one) [J]. Used only in the energy ledger of
/// contacts still open.
inline double tangential_stored(const TangentialSpring& sp, const TangentialLaw& law) {
  return 0.5 * sp.force.squaredNorm() / law.kt0;
}

}  // namespace millsim::soft

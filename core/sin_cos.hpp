#pragma once
// Sine and cosine of one angle together, for the vial's motion (docs/model.md §2): the event
// engine evaluates the vial at every step of a wall search and at every impact, six or seven
// angles per event. In a loop over angles this takes about 100 instructions and 15 ns for the
// pair where glibc's sin and cos take 155 and 26 ns, and 22 ns where each angle waits for the
// last result (glibc 26): a wall search waits for each frame. Within one unit in the last
// place, as glibc's (a test checks it against long double).
#include <cmath>
#include <cstdint>

namespace millsim {

struct SinCos {
  double sin, cos;
};

/// sin(x) and cos(x) [x in rad], each within 1 ulp of the exact value for |x| < 2^15 (worst
/// 0.86 ulp measured on 9 M random angles and next to multiples of pi/2, where glibc's is 0.56;
/// tests/core/test_sin_cos.cpp checks 1 ulp).
/// Exact at 0, the sign of -0 kept. Beyond 2^15 rad, where k times the third part of pi/2 is no
/// longer small against r's last place (the SPEX vial's phase passes it after 296 s of simulated
/// time), and for inf and NaN: the library's sin and cos (0.56 ulp measured), slower.
///
/// x = k pi/2 + r with |r| <= pi/4 (Cody and Waite's reduction: pi/2 in three parts, the first
/// two of 33 bits so that k times them is exact), r carried as r + lo; then
/// polynomials in z = r^2 on [0, (pi/4)^2], least-squares fits weighted to the relative error
/// (sin 1.2e-17, cos 5.9e-19; their coefficients are the fits rounded to double), with lo's
/// first-order terms; the quadrant k mod 4 swaps and signs them.
inline SinCos sin_cos(double x) {
  if (!(std::fabs(x) < 0x1p15)) return {std::sin(x), std::cos(x)};
  if (x == 0) return {x, 1.0};
  constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
  constexpr double kPiOver2a = 0x1.921fb54400000p+0;   // pi/2 to 33 bits
  constexpr double kPiOver2b = 0x1.0b4611a600000p-34;  // the next 33 bits
  constexpr double kPiOver2c = 0x1.3198a2e037073p-69;  // the rest, rounded (1e-37 left)
  // k = x 2/pi rounded to an integer: adding and subtracting 1.5 2^52 rounds to nearest (the
  // default rounding mode; nothing here is compiled with -ffast-math).
  const double k = (x * kTwoOverPi + 0x1.8p52) - 0x1.8p52;
  const double y = x - k * kPiOver2a;  // exact: k has at most 15 bits, so k a is exact, and x is near it
  const double w = k * kPiOver2b;      // exact likewise
  // y - w = r + lo exactly (Knuth's two-sum: |w| may exceed |y| near a multiple of pi/2), and
  // the third part of pi/2 into lo. The polynomials take r, the first-order terms lo: the
  // path from x to the result waits for r only, not for lo.
  const double r = y - w;
  const double bv = r - y;
  const double lo = ((y - (r - bv)) - (w + bv)) - k * kPiOver2c;
  const double z = r * r, z2 = z * z;
  // sin(r + lo) = r + r^3 S(z) + lo cos r, to first order in lo; S by Estrin's scheme (pairs of
  // terms side by side: half the latency of Horner's, the event engine's wall search waits for it).
  const double s_poly = (-0x1.5555555555548p-3 + z * 0x1.111111110f806p-7) +
                        z2 * ((-0x1.a01a019c05de8p-13 + z * 0x1.71de356f192bfp-19) +
                              z2 * (-0x1.ae5e60589a891p-26 + z * 0x1.5d917c64e2a86p-33));
  const double s = r + ((z * r) * s_poly + lo * (1.0 - 0.5 * z));
  // cos(r + lo) = 1 - z/2 + z^2 C(z) - lo sin r; 1 - z/2 is rounded and its rounding error
  // ((1 - v) - z/2, exact) added back with the small terms.
  const double c_poly = (0x1.555555555554bp-5 + z * -0x1.6c16c16c15091p-10) +
                        z2 * ((0x1.a01a019c9d862p-16 + z * -0x1.27e4f7fcda724p-22) +
                              z2 * (0x1.1ee9e3d0b6e3fp-29 + z * -0x1.8faac05c4982dp-37));
  const double half_z = 0.5 * z;
  const double v = 1.0 - half_z;
  const double c = v + (((1.0 - v) - half_z) + (z2 * c_poly - r * lo));
  // Quadrant: sin(r + q pi/2), cos(r + q pi/2) for q = k mod 4 (two's complement: also for k < 0).
  const auto q = static_cast<std::int64_t>(k) & 3;
  const double sin_x = (q & 1) ? c : s;
  const double cos_x = (q & 1) ? s : c;
  return {(q & 2) ? -sin_x : sin_x, ((q + 1) & 2) ? -cos_x : cos_x};
}

}  // namespace millsim

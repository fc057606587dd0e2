#pragma once
// Numbers as text: one way for the resolved scene, the JSON summary and the flags turned into
// --set lines.
#include <charconv>
#include <cmath>
#include <string>

namespace millsim {

/// The shortest text that reads back as the same double: 0.7, not 0.69999999999999996.
inline std::string shortest_text(double x) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, x).ptr);
}

/// The shortest text t whose double x gives to_si(x) == si exactly: what a scene file must say
/// in its own unit for the loader's conversion to_si (core/units.hpp) to give si back. The
/// naive si / to_si(1) can be an ulp off (2.3600000000000003 mm, which reads back 4e-19 m away),
/// so the doubles within 16 ulps of it are tried; the original text's double is among them
/// for any value the loader made. Where none converts back (a value the loader never made),
/// the naive one.
template <class ToSi>
std::string unit_text(double si, ToSi to_si) {
  const double guess = si / to_si(1.0);
  if (!std::isfinite(guess) || si == 0) return shortest_text(guess);
  std::string best;
  for (int k = 0; k <= 16; ++k)  // outward from the guess: of equal lengths, the nearer kept
    for (const double toward : {-INFINITY, INFINITY}) {
      double x = guess;
      for (int step = 0; step < k; ++step) x = std::nextafter(x, toward);
      if (to_si(x) != si) continue;
      std::string t = shortest_text(x);
      if (best.empty() || t.size() < best.size()) best = std::move(t);
      if (k == 0) break;
    }
  return best.empty() ? shortest_text(guess) : best;
}

}  // namespace millsim

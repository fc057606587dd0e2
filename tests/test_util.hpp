#pragma once
// Helpers shared by the suites: scenes from TOML text (through the real loader), impact
// collectors, a relative tolerance.
#include "core/impact.hpp"
#include "core/scene_loader.hpp"

#include <doctest/doctest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace millsim::test {

inline Scene scene_from(const std::string& toml, const std::vector<std::string>& overrides = {}) {
  return load_scene_string(toml, "test.toml", overrides).scene;
}

/// Ball b of an array of 3 coordinates per ball (the sweeps' flat arrays).
inline Vec3 ball_at(const std::vector<double>& a, std::size_t b) { return {a[3 * b], a[3 * b + 1], a[3 * b + 2]}; }

/// A number as TOML text, exactly (round-trips through the loader).
inline std::string fmt(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

/// value within a relative tolerance eps: doctest::Approx with its scale at 0. Approx's
/// default scale of 1 adds eps in absolute terms, which for SI quantities of 1e-6 m or 1e-5 s
/// passes any value; use this for those.
inline doctest::Approx rel(double value, double eps) { return doctest::Approx(value).epsilon(eps).scale(0); }

inline std::string source_path(const std::string& rel) { return std::string(MILLSIM_SOURCE_DIR) + "/" + rel; }

/// The shipped SPEX scene (configs/spex8000.toml, the horizontal reading) with overrides.
inline Scene spex_scene(const std::vector<std::string>& overrides = {}) {
  return load_scene_file(source_path("configs/spex8000.toml"), overrides).scene;
}

/// Bit-for-bit equality of two impact logs, field by field (padding bytes excluded), over the
/// fields of core/impact_fields.inl.
inline bool identical(const std::vector<Impact>& a, const std::vector<Impact>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
#define MILLSIM_IMPACT_FIELD(type, name, storage, unit, meaning) \
  if (std::memcmp(&a[k].name, &b[k].name, sizeof a[k].name) != 0) return false;
#include "core/impact_fields.inl"
#undef MILLSIM_IMPACT_FIELD
  }
  return true;
}

/// FNV-1a (64 bit) over every field of every impact, in the order of core/impact_fields.inl
/// (padding excluded): a fingerprint of an impact log for the golden tests.
inline std::uint64_t log_digest(const std::vector<Impact>& log) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t k = 0; k < n; ++k) h = (h ^ b[k]) * 1099511628211ull;
  };
  for (const Impact& im : log) {
#define MILLSIM_IMPACT_FIELD(type, name, storage, unit, meaning) mix(&im.name, sizeof im.name);
#include "core/impact_fields.inl"
#undef MILLSIM_IMPACT_FIELD
  }
  return h;
}

struct Collect final : ImpactSink {
  std::vector<Impact> impacts;
  void consume(std::span<const Impact> im) override { impacts.insert(impacts.end(), im.begin(), im.end()); }
};

}  // namespace millsim::test

#pragma once
// Helpers shared by the suites: scenes from TOML text (through the real loader), impact
// collectors.
#include "core/impact.hpp"
#include "core/scene_loader.hpp"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace millsim::test {

inline Scene scene_from(const std::string& toml, const std::vector<std::string>& overrides = {}) {
  return load_scene_string(toml, "test.toml", overrides).scene;
}

/// A number as TOML text, exactly (round-trips through the loader).
inline std::string fmt(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

inline std::string source_path(const std::string& rel) { return std::string(MILLSIM_SOURCE_DIR) + "/" + rel; }

/// Bit-for-bit equality of two impact logs, field by field (padding bytes excluded).
inline bool identical(const std::vector<Impact>& a, const std::vector<Impact>& b) {
  if (a.size() != b.size()) return false;
  auto same = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  for (std::size_t k = 0; k < a.size(); ++k) {
    const Impact &p = a[k], &q = b[k];
    if (!(same(p.t, q.t) && same(p.dissipated_J, q.dissipated_J) && same(p.dissipated_normal_J, q.dissipated_normal_J) &&
          same(p.dissipated_tangential_J, q.dissipated_tangential_J) && same(p.impact_angle_deg, q.impact_angle_deg) &&
          same(p.v_n, q.v_n) && same(p.v_t, q.v_t) && same(p.duration_s, q.duration_s) &&
          same(p.max_overlap_m, q.max_overlap_m) && same(p.wall_work_J, q.wall_work_J) &&
          same(p.contact_x_m, q.contact_x_m) && same(p.contact_y_m, q.contact_y_m) && same(p.contact_z_m, q.contact_z_m) && p.i == q.i && p.j == q.j &&
          p.flags == q.flags && p.kind == q.kind))
      return false;
  }
  return true;
}

/// FNV-1a (64 bit) over every field of every impact, in declaration order (padding excluded):
/// a fingerprint of an impact log for the golden tests.
inline std::uint64_t log_digest(const std::vector<Impact>& log) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t k = 0; k < n; ++k) h = (h ^ b[k]) * 1099511628211ull;
  };
  for (const Impact& im : log) {
    for (const double* d : {&im.t, &im.dissipated_J, &im.dissipated_normal_J, &im.dissipated_tangential_J, &im.impact_angle_deg,
                            &im.v_n, &im.v_t, &im.duration_s, &im.max_overlap_m, &im.wall_work_J, &im.contact_x_m,
                            &im.contact_y_m, &im.contact_z_m})
      mix(d, sizeof *d);
    mix(&im.i, sizeof im.i);
    mix(&im.j, sizeof im.j);
    mix(&im.flags, sizeof im.flags);
    mix(&im.kind, sizeof im.kind);
  }
  return h;
}

struct Collect final : ImpactSink {
  std::vector<Impact> impacts;
  void consume(std::span<const Impact> im) override { impacts.insert(impacts.end(), im.begin(), im.end()); }
};

}  // namespace millsim::test

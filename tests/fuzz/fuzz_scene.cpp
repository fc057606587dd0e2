// libFuzzer target over the scene loader and the --set parser: whatever the bytes,
// loading either succeeds or throws ConfigError with a message; never a crash, a hang, another
// exception or a sanitizer report. The first byte picks the mode:
//   even: the rest is a scene file;
//   odd:  the rest is lines of --set overrides applied to the shipped SPEX 8000 scene.
// A scene that loads must load again from its scene_to_toml text (the text every run file
// stores). That its values also read back to the same bits (unit_text) is held by the unit
// tests (tests/core/test_scene_loader.cpp), over the shipped scenes and random values.
#include "core/scene_loader.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace {

// The shipped SPEX 8000 scene (configs/spex8000.toml without comments), the base for --set.
constexpr const char* kBase = R"(
[vial]
diameter_mm = 38.0
length_mm = 57.0
[motion]
frequency_hz = 20.0
[[motion.translation]]
axis = "x"
amplitude_mm = 25.0
phase_deg = 0.0
[[motion.translation]]
axis = "y"
amplitude_mm = 12.5
phase_deg = 90.0
harmonic = 2
[motion.precession]
axis = "z"
tilt_deg = 15.0
rate_rpm = 1200.0
[balls]
diameter_mm = 4.76
total_mass_g = 25.0
[material]
youngs_modulus_gpa = 200.0
friction = 0.4
restitution = 0.7
[powder]
mass_g = 5.0
[run]
duration_s = 1.0
warmup_s = 0.2
seed = 1
)";

void round_trip(const millsim::Scene& s) {
  const std::string text = millsim::scene_to_toml(s);
  try {
    (void)millsim::load_scene_string(text, "round-trip");
  } catch (const millsim::ConfigError& e) {
    std::fprintf(stderr, "scene_to_toml wrote a scene the loader refuses: %s\n%s\n", e.what(), text.c_str());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view rest(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    if (data[0] % 2 == 0) {
      round_trip(millsim::load_scene_string(rest, "fuzz.toml").scene);
    } else {
      std::vector<std::string> overrides;
      std::size_t a = 0;
      for (std::size_t b; (b = rest.find('\n', a)) != std::string_view::npos; a = b + 1) overrides.emplace_back(rest.substr(a, b - a));
      overrides.emplace_back(rest.substr(a));
      round_trip(millsim::load_scene_string(kBase, "spex8000.toml", overrides).scene);
    }
  } catch (const millsim::ConfigError&) {
    // the expected outcome for bad input: a message naming the key and the rule
  }
  return 0;
}

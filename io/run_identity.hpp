#pragma once
// What makes two runs the same run: the build, the engine and the resolved scene. A run file,
// its checkpoint and the run that resumes them must agree on all three; identity_mismatch is
// the one place that decides it.
#include <optional>
#include <string>

namespace millsim {

struct RunIdentity {
  std::string version;     ///< millsim version that wrote it
  std::string engine;      ///< "soft" | "event"
  std::string scene_toml;  ///< scene_to_toml of the resolved scene
};

/// Why `found` (of `what`, e.g. "the checkpoint") is not the run `expected`, or nothing when
/// they are the same run.
inline std::optional<std::string> identity_mismatch(const RunIdentity& expected, const RunIdentity& found,
                                                    const std::string& what) {
  if (found.version != expected.version)
    return what + " was written by millsim " + found.version + ", this is millsim " + expected.version +
           "; a run resumes only with the version that started it (the state and the physics may differ)";
  if (found.engine != expected.engine) return what + " holds a run of engine " + found.engine + ", not " + expected.engine;
  if (found.scene_toml != expected.scene_toml) return what + " holds another scene";
  return std::nullopt;
}

}  // namespace millsim

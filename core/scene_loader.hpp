#pragma once
// Scene config loading and validation (TOML, keys documented in configs/README.md).
// Every rule violation is a ConfigError whose message names the key, the file and line where
// the TOML library gives it, and the rule; nothing is silently clamped.
#include "core/scene.hpp"

#include <stdexcept>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace millsim {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct LoadedScene {
  Scene scene;
  std::vector<std::string> warnings;  ///< legal but risky settings (e.g. few steps per contact)
};

/// Load a scene from a TOML file. `overrides` are "section.key=value" strings (the CLI's --set),
/// applied before validation so they obey exactly the same rules as the file.
LoadedScene load_scene_file(const std::string& path, const std::vector<std::string>& overrides = {});
/// The text of a scene file (what load_scene_file parses); throws ConfigError if unreadable.
std::string read_scene_text(const std::string& path);
/// Same, from TOML text; `source_name` is used in messages.
LoadedScene load_scene_string(std::string_view toml_text, const std::string& source_name,
                              const std::vector<std::string>& overrides = {});

/// The --set overrides of a run window, exactly (%.17g): run.duration_s and run.warmup_s for
/// those given. Used by every command that takes --duration / --warmup.
std::vector<std::string> window_overrides(std::optional<double> duration_s, std::optional<double> warmup_s);

/// Levenshtein distance (for "did you mean" suggestions).
std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace millsim

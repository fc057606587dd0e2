#pragma once
// The engine factory, beside the engines: the one place that knows every engine (docs/model.md §6).
// core knows none of them; compare and app reach them only through this and core/engine.hpp.
#include "core/engine.hpp"

#include <memory>
#include <string>
#include <vector>

namespace millsim {

enum class EngineKind { soft, event };
/// "soft" | "soft_sphere" | "event" | "event_driven"; throws std::invalid_argument otherwise.
EngineKind parse_engine_kind(const std::string& name);
const char* engine_name(EngineKind k);
/// The engine's model tag (its checkpoint part's name): it changes with the engine's state or
/// model, so what an earlier build computed (a checkpoint, a study cell) is not taken for today's.
const char* engine_model_tag(EngineKind k);

/// The engine's own checks of a scene (its settings, and whether it can model the scene at
/// all), before anything is built: throws ConfigError naming the key, or std::invalid_argument
/// for a scene outside what the engine models; returns warnings (one line each).
std::vector<std::string> validate_scene(EngineKind kind, const Scene& scene);

/// Builds the engine on `scene` (validating it first).
std::unique_ptr<Engine> make_engine(EngineKind kind, const Scene& scene);

}  // namespace millsim

#include "engines/make_engine.hpp"

#include "event_driven/event_engine.hpp"
#include "soft_sphere/soft_engine.hpp"

#include <stdexcept>

namespace millsim {

EngineKind parse_engine_kind(const std::string& name) {
  if (name == "soft" || name == "soft_sphere") return EngineKind::soft;
  if (name == "event" || name == "event_driven") return EngineKind::event;
  throw std::invalid_argument("unknown engine '" + name + "': use soft or event");
}

const char* engine_name(EngineKind k) { return k == EngineKind::soft ? "soft" : "event"; }

const char* engine_model_tag(EngineKind k) {
  return k == EngineKind::soft ? soft::SoftSphereEngine::kModelTag : event::EventDrivenEngine::kModelTag;
}

std::vector<std::string> validate_scene(EngineKind kind, const Scene& scene) {
  switch (kind) {
    case EngineKind::soft: return soft::SoftSphereEngine::validate(scene);
    case EngineKind::event: return event::EventDrivenEngine::validate(scene);
  }
  throw std::invalid_argument("unknown engine kind");
}

std::unique_ptr<Engine> make_engine(EngineKind kind, const Scene& scene) {
  switch (kind) {
    case EngineKind::soft: return std::make_unique<soft::SoftSphereEngine>(scene);
    case EngineKind::event: return std::make_unique<event::EventDrivenEngine>(scene);
  }
  throw std::invalid_argument("unknown engine kind");
}

}  // namespace millsim

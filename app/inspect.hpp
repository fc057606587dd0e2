#pragma once
// Looking before and after a run: `millsim info` (what a run file holds: the headline E_d with
// its error, the ledger, the settings), `millsim check` (a scene validated, resolved and costed
// before it runs), the list of shipped scenes, and the cost estimate the run's warnings use.
#include "core/engine.hpp"
#include "core/scene.hpp"
#include "engines/make_engine.hpp"

#include <string>
#include <vector>

namespace millsim {

/// What a run is expected to cost, before it runs.
struct CostEstimate {
  double wall_s = 0;       ///< expected wall time [s]
  std::string how;         ///< the basis of the estimate, for the message
  double frames = 0;       ///< frames it will store
  double frame_bytes = 0;  ///< their size in the run file [bytes]
};
/// The soft engine's cost is its steps x balls at about 30 ns a ball-step (docs/performance.md);
/// the event engine's is measured on a probe of the first 0.01 s (or less) of the same scene.
CostEstimate estimate_cost(EngineKind kind, const Engine& engine, const Scene& scene, double t_from, double frames_every_s);
/// "3.2 min", "10 h": a wall time for a message.
std::string rough_duration(double s);

/// `millsim info FILE.h5`: prints what the run file holds. Throws ConfigError for a file that
/// is not a millsim run file.
int cmd_info(const std::string& path);

/// `millsim check`: prints the resolved scene as TOML, then per engine whether it can run it and
/// what it would cost. `warnings` are the loader's. Returns 0 when every engine can, else 2.
int print_check(const Scene& scene, const std::vector<EngineKind>& kinds, double frames_every_s,
                const std::vector<std::string>& warnings);

/// `millsim run --list-scenes`: the shipped scenes (share/millsim/configs) with the first line
/// of each file's comment.
int list_scenes();

}  // namespace millsim

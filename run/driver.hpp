#pragma once
// The run driver: advances an engine through warm-up and measuring window on a target clock,
// and hands impacts, samples and ticks to the observers (run/observer.hpp). Shared by the
// session (`millsim run`, the study), the tradeoff tool and the benchmarks.
#include "io/checkpoint_file.hpp"
#include "run/observer.hpp"
#include "run/progress_observer.hpp"

#include <atomic>
#include <string>
#include <vector>

namespace millsim {

struct RunOptions {
  double series_interval_s = 0;   ///< energy series sampling interval [s]; 0 = duration / 1000
  double max_wall_s = 0;          ///< wall-time budget of this call [s]; beyond it the run stops with an error; 0 = none
  double frames_every_s = 0;      ///< frames into the run file every this many simulated s; 0 = none
  /// Set (e.g. by a SIGINT/SIGTERM handler) to stop at the next poll (every 0.01 simulated s):
  /// the run then ends there with a complete summary over the window simulated so far.
  const std::atomic<bool>* stop = nullptr;
  /// Checkpoints: the whole state every this many simulated seconds, into checkpoint_path
  /// (written aside and renamed, so a kill leaves the last good one); 0 = none. With a stop
  /// flag and a checkpoint_path, a stopped run also writes one where it stopped.
  double checkpoint_every_s = 0;
  std::string checkpoint_path;
  /// Continue from this checkpoint instead of starting at t = 0. The engine must be freshly
  /// built from the checkpoint's scene (the session checks that) and the writer reopened at it.
  const RunCheckpoint* resume = nullptr;
  /// Stored in every checkpoint so `millsim run --resume` can rebuild the scene exactly (see
  /// RunCheckpoint::scene_source_toml); left empty by callers that rebuild it themselves.
  std::string scene_source_name, scene_source_toml;
  std::vector<std::string> scene_overrides;
  ProgressCallback progress;      ///< progress reports; empty: none
  /// Further observers (caller-owned), after the standard ones and before the run file's.
  std::vector<Observer*> extra_observers;
};

/// Run `engine` (freshly built from `scene`) to scene.run.duration_s. If `writer` is given the
/// impacts stream into it, and the summary, spectra and series are written at the end.
RunOutcome run_engine(Engine& engine, const Scene& scene, const RunOptions& opts, H5RunWriter* writer);

}  // namespace millsim

#pragma once
// One session of a run: starts it into a new file, or resumes it from the checkpoint next to
// its file, for both `millsim run` and the study runner. The run's identity (version, engine,
// scene) is checked here, once, against the checkpoint and against the file; the session also
// writes the XDMF sidecar of the frames and removes the checkpoint when the run completes.
#include "io/checkpoint_file.hpp"
#include "run/driver.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace millsim {

/// The identity of a run of `engine` on `scene` with this build.
RunIdentity identity_of(const Engine& engine, const Scene& scene);

/// `millsim run --resume FILE.h5`: the checkpoint next to FILE.h5, of this version. Throws with
/// the reason when there is none or it belongs to another version.
RunCheckpoint checkpoint_to_resume(const std::string& run_file);
/// The checkpoint next to `run_file` if it is one of the run `run`; else nothing (a study cell
/// then starts afresh: a checkpoint of an older study or version is never resumed).
std::optional<RunCheckpoint> fitting_checkpoint(const std::string& run_file, const RunIdentity& run);

struct SessionOptions {
  /// Refuse to start when the file's folder has less free space than this [bytes]: a run
  /// needs room for its impact table. 0: no check.
  std::uintmax_t min_free_bytes = 0;
  /// Compress /impacts at this deflate level (1-9; 0: none). The data are the same either way.
  int impact_deflate_level = 0;
  /// Store the impact table (RunAttributes::impacts_kept). Unset: a new file keeps it, a resumed
  /// one does as it did. Set, a resumed file must have done the same (else std::runtime_error).
  std::optional<bool> keep_impacts;
};

class Session {
 public:
  /// Creates `run_file` (resume == nullptr) or reopens it at the checkpoint `resume`, which
  /// must be one of `engine` on `scene`; `engine` is freshly built from `scene`.
  Session(Engine& engine, const Scene& scene, const std::string& run_file, const RunCheckpoint* resume,
          const SessionOptions& options = {});
  ~Session();
  /// Runs to the end (or to a stop): `opts`' checkpoint path and resume point are the session's.
  RunOutcome run(RunOptions opts);
  const std::string& checkpoint_path() const { return checkpoint_path_; }
  /// The XDMF file written beside a run file with frames, else "".
  const std::string& xdmf_path() const { return xdmf_path_; }
  std::size_t frames_written() const;

 private:
  Engine& engine_;
  const Scene& scene_;
  std::string run_file_, checkpoint_path_, xdmf_path_;
  const RunCheckpoint* resume_;
  std::unique_ptr<H5RunWriter> writer_;
};

}  // namespace millsim

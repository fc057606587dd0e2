#pragma once
// A checkpoint: what a run needs to continue exactly where it was, kept in its own HDF5 file
// next to the run's (`checkpoint_path_for`). The run file grows by appends while the run
// goes; a checkpoint is replaced whole, atomically, so it lives apart from it.
#include "io/run_file.hpp"
#include "io/run_identity.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace millsim {

struct RunCheckpoint {
  RunIdentity identity;
  /// How the scene was built (`millsim run`: the scene file's text, its name and the --set
  /// overrides), so a resume rebuilds it as it was built, and says which file and overrides it
  /// came from. Empty when the caller rebuilds the scene itself (a study cell).
  std::string scene_source_name, scene_source_toml;
  std::vector<std::string> scene_overrides;
  double time_s = 0;                ///< simulated time of the state [s]
  std::uint64_t impacts_in_file = 0, frames_in_file = 0;
  double frames_every_s = 0;        ///< the run's frame interval (a resumed run keeps it) [s]
  double checkpoint_every_s = 0;    ///< the run's checkpoint interval [s]
  std::vector<std::uint8_t> state;  ///< engine and run-driver state (StateWriter bytes)
  ResumePoint resume_point() const { return {impacts_in_file, frames_in_file}; }
};

/// "out/run.h5" -> "out/run.checkpoint.h5".
std::string checkpoint_path_for(const std::string& run_file);
/// Writes `c` (and the balls' state as readable columns, /balls) to path + ".tmp", syncs it to
/// disk and renames it over `path`: a kill at any instant leaves the previous checkpoint whole.
void write_checkpoint_file(const std::string& path, const RunCheckpoint& c, const Columns& balls);
/// Reads a checkpoint; throws with the path and the reason for a missing, foreign or damaged file.
RunCheckpoint read_checkpoint_file(const std::string& path);

}  // namespace millsim

#pragma once
// `millsim compare`: load a study, run (or reuse) its cells, and write the report and figures.
// Shared by the plain binary (threads, --shard/--merge for job arrays) and the MPI binary
// (one shard per rank, rank 0 gathers the report).
#include <functional>
#include <string>
#include <vector>

namespace millsim::compare {

struct CompareCommand {
  std::string study, output, engines, shard;
  std::vector<std::string> merge;
  int jobs = 0;
  bool quick = false, no_plots = false, quiet = false;
  bool keep_impacts = false;  ///< store each cell's impact table (RunnerOptions::keep_impacts)
};

/// Returns the process exit code; throws ConfigError / std::runtime_error on bad input or
/// failed cells. With size > 1 (MPI ranks) each rank runs shard rank+1 of size, `barrier` waits
/// for all ranks, and rank 0 writes the report.
int run_compare(const CompareCommand& args, const std::function<void()>& barrier = {}, int rank = 0, int size = 1);

}  // namespace millsim::compare

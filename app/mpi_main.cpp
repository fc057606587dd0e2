// millsim-mpi compare: the study's cells spread over MPI ranks (one shard per rank, records in
// one shared output folder), rank 0 gathers the report. Same options as `millsim compare`.
#include "compare/command.hpp"
#include "core/scene_loader.hpp"

#include <CLI/CLI.hpp>
#define OMPI_SKIP_MPICXX 1  // the C API only: no C++ bindings to link
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <iostream>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  CLI::App app{"millsim-mpi: a millsim study spread over MPI ranks"};
  app.require_subcommand(1);
  millsim::compare::CompareCommand ca;
  CLI::App* compare = app.add_subcommand("compare", "run a study, one shard per rank; rank 0 writes the report");
  compare->add_option("study", ca.study, "study file (TOML)")->required()->check(CLI::ExistingFile);
  compare->add_option("-o,--output", ca.output, "output folder, shared by all ranks");
  compare->add_option("--jobs", ca.jobs, "threads per rank (default 1)")->default_val(1);
  compare->add_flag("--quick", ca.quick, "apply the study's [study.quick] settings");
  compare->add_option("--engines", ca.engines, "comma-separated engines, replacing the study's");
  compare->add_flag("--keep-impacts", ca.keep_impacts,
                    "store every cell's impact table in its run file (default: summaries, spectra and series only)");
  compare->add_flag("--no-plots", ca.no_plots, "skip the figures");
  compare->add_flag("--quiet", ca.quiet, "no progress lines");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = rank == 0 ? app.exit(e) : 1;
    MPI_Finalize();
    return code;
  }
  int rc = 0;
  try {
    rc = millsim::compare::run_compare(ca, [] { MPI_Barrier(MPI_COMM_WORLD); }, rank, size);
  } catch (const millsim::ConfigError& e) {
    if (rank == 0) std::cerr << "error: " << e.what() << "\n";
    rc = 2;
  } catch (const std::exception& e) {
    std::cerr << "error (rank " << rank << "): " << e.what() << "\n";
    rc = 1;
  }
  MPI_Finalize();
  return rc;
}

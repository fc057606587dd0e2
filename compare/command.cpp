#include "compare/command.hpp"
#include "engines/make_engine.hpp"

#include "compare/plots.hpp"
#include "compare/report.hpp"
#include "compare/runner.hpp"
#include "compare/study.hpp"
#include "core/scene_loader.hpp"

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <chrono>
#include <cmath>
#include <sstream>

namespace millsim::compare {

namespace {

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

}  // namespace

int run_compare(const CompareCommand& a, const std::function<void()>& barrier, int rank, int size) {
  Study study = load_study(a.study, a.quick, split_commas(a.engines));
  const std::string dir = a.output.empty() ? "out/" + study.name + (a.quick ? "_quick" : "") : a.output;
  RunnerOptions ro;
  ro.out_dir = dir;
  ro.jobs = a.jobs;
  ro.progress = !a.quiet;
  ro.checkpoint_every_s = study.checkpoint_every_s;
  ro.keep_impacts = a.keep_impacts;
  if (size > 1) {  // MPI: one shard per rank, all writing records into the same folder
    if (!a.shard.empty() || !a.merge.empty()) throw ConfigError("--shard and --merge do not combine with MPI ranks");
    ro.shard_k = rank + 1, ro.shard_n = size;
    ro.progress = ro.progress && rank == 0;
  } else if (!a.shard.empty()) {
    int k = 0, n = 0;
    char slash = 0;
    std::istringstream in(a.shard);
    if (!(in >> k >> slash >> n) || slash != '/' || n < 1 || k < 1 || k > n || !in.eof())
      throw ConfigError("--shard " + a.shard + ": expected K/N with 1 <= K <= N, e.g. --shard 2/8");
    ro.shard_k = k, ro.shard_n = n;
  }
  const std::vector<Cell> cells = expand_cells(study);
  std::vector<CellResult> results(cells.size());
  double wall_s = NAN;  // the cells' wall time in this command (single machine, not merged)
  if (!a.merge.empty()) {
    std::vector<std::string> missing;
    for (const Cell& c : cells) {
      std::optional<CellResult> r;
      for (const auto& d : a.merge)
        if (!r) r = load_cell_result(d, c);
      if (!r) missing.push_back(c.label);
      else results[c.index] = std::move(*r);
    }
    if (!missing.empty())
      throw std::runtime_error(std::to_string(missing.size()) + " of " + std::to_string(cells.size()) +
                               " cells have no finished record in the merged folders (first: " + missing.front() +
                               "); run the missing shards first");
  } else if (size > 1) {
    bool failed = false;
    try {
      run_cells(cells, ro);
    } catch (const std::exception& e) {
      std::cerr << "rank " << rank << ": " << e.what() << "\n";
      failed = true;
    }
    barrier();  // every rank's cells are on disk
    if (rank != 0) return failed ? 1 : 0;
    for (const Cell& c : cells) {
      auto r = load_cell_result(dir, c);
      if (!r) throw std::runtime_error("cell " + c.label + " has no finished record after all ranks ran");
      results[c.index] = std::move(*r);
    }
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    auto got = run_cells(cells, ro);
    wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (ro.shard_n > 1) {
      std::cout << "shard " << ro.shard_k << "/" << ro.shard_n << " finished in " << dir
                << "; when every shard is done: millsim compare " << a.study << " --merge DIR1 DIR2 ... -o OUT\n";
      return 0;
    }
    for (std::size_t k = 0; k < cells.size(); ++k) results[k] = std::move(*got[k]);
  }
  const std::string report = write_report(study, cells, results, dir, wall_s);
  if (!a.no_plots) draw_figures(study.figures, dir);
  if (!a.quiet) {
    for (const std::string& line : verdict_lines(study, average_over_seeds(cells, results))) std::cout << line << "\n";
    if (std::isfinite(wall_s)) std::cout << "The cells took " << wall_s << " s of wall time.\n";
    std::cout << "Report: " << dir << "/report.md, table: " << dir << "/cells.csv, data: " << dir << "/study.h5\n";
  }
  return 0;
}


}  // namespace millsim::compare

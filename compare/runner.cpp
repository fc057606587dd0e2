#include "compare/runner.hpp"
#include "core/contact_scales.hpp"

#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "run/session.hpp"
#include "millsim/version.hpp"

#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

namespace millsim::compare {

namespace fs = std::filesystem;

std::string cell_record_path(const std::string& dir, const Cell& c) {
  return (fs::path(dir) / "cells" / (c.label + "_" + c.key.substr(0, 8) + ".toml")).string();
}
std::string cell_h5_path(const std::string& dir, const Cell& c) {
  return (fs::path(dir) / "cells" / (c.label + "_" + c.key.substr(0, 8) + ".h5")).string();
}

namespace {

std::string num(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  std::string s = b;
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}
std::string array(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + num(v[k]);
  return s + "]";
}
std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') o += '\\';
    o += ch;
  }
  return o + "\"";
}

void write_record(const std::string& path, const Cell& c, const CellResult& r) {
  std::ostringstream o;
  o << "# millsim study cell record: written when the cell finished; reused while the key matches\n";
  o << "key = " << quoted(c.key) << "\nlabel = " << quoted(c.label) << "\nmillsim_version = " << quoted(kVersion) << "\n";
  o << "impacts_kept = " << (r.impacts_kept ? "true" : "false") << "\n";
  o << "\n[summary]\n";
  for (const auto& [k, v] : r.summary.to_values().items) {
    o << quoted(k) << " = ";
    if (auto d = std::get_if<double>(&v)) o << num(*d);
    else if (auto n = std::get_if<long long>(&v)) o << *n;
    else o << quoted(std::get<std::string>(v));
    o << "\n";
  }
  o << "\n[spectra]\nenergy_edges_J = " << array(r.energy_edges_J) << "\nenergy_fraction = " << array(r.energy_fraction)
    << "\nangle_edges_deg = " << array(r.angle_edges_deg)
    << "\nangle_dissipation_fraction = " << array(r.angle_dissipation_fraction) << "\n";
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << o.str();
    if (!out) throw std::runtime_error(tmp + ": cannot write the cell record (disk full?)");
  }
  fs::rename(tmp, path);  // atomic: a record exists only for a finished cell
}

std::vector<double> read_array(const toml::table& t, const char* key) {
  std::vector<double> v;
  if (const toml::array* a = t[key].as_array())
    for (const auto& e : *a) v.push_back(e.value<double>().value_or(NAN));
  return v;
}

CellResult run_one(const Cell& c, const std::string& dir, double checkpoint_every_s, bool keep_impacts) {
  CellResult r;
  r.h5_path = cell_h5_path(dir, c);
  r.impacts_kept = keep_impacts;
  SessionOptions so;
  so.keep_impacts = keep_impacts;
  auto engine = make_engine(c.engine, c.scene);
  std::optional<RunCheckpoint> resume = fitting_checkpoint(r.h5_path, identity_of(*engine, c.scene));
  std::unique_ptr<Session> session;
  if (resume) {
    try {
      session = std::make_unique<Session>(*engine, c.scene, r.h5_path, &*resume, so);
    } catch (const std::exception&) {  // the cell's file does not fit its checkpoint (or the impact table kept): start afresh
      resume.reset();
    }
  }
  if (!session) session = std::make_unique<Session>(*engine, c.scene, r.h5_path, nullptr, so);
  RunOptions opts;
  opts.checkpoint_every_s = checkpoint_every_s;
  r.resumed_from_s = resume ? resume->time_s : NAN;
  RunOutcome out = session->run(opts);
  r.summary = std::move(out.summary);
  r.energy_edges_J = out.tallies->energy_edges_J();
  r.energy_fraction = out.tallies->energy_fraction();
  r.angle_edges_deg = out.tallies->angle_edges_deg();
  r.angle_dissipation_fraction = out.tallies->angle_energy_fraction();
  return r;
}

std::string duration(double s) {
  char b[32];
  if (s < 90) std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 5400) std::snprintf(b, sizeof b, "%.0f min", s / 60);
  else std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  return b;
}

}  // namespace

std::optional<CellResult> load_cell_result(const std::string& dir, const Cell& c) {
  const std::string path = cell_record_path(dir, c);
  if (!fs::exists(path)) return std::nullopt;
  toml::table t;
  try {
    t = toml::parse_file(path);
  } catch (const toml::parse_error&) {
    return std::nullopt;  // a damaged record: run the cell again
  }
  if (t["key"].value<std::string>().value_or("") != c.key) return std::nullopt;
  CellResult r;
  r.reused = true;
  r.impacts_kept = t["impacts_kept"].value<bool>().value_or(true);  // records before the key kept them
  r.h5_path = cell_h5_path(dir, c);
  ValueList values;
  if (const toml::table* s = t["summary"].as_table())
    for (const auto& [k, v] : *s) {
      const std::string key(k.str());
      if (v.is_integer()) values.set(key, static_cast<long long>(*v.value<std::int64_t>()));
      else if (v.is_floating_point()) values.set(key, *v.value<double>());
      else if (v.is_string()) values.set(key, *v.value<std::string>());
    }
  std::optional<RunSummary> summary = RunSummary::from_values(values);
  if (!summary) return std::nullopt;  // a record of an older layout: run the cell again
  r.summary = std::move(*summary);
  if (const toml::table* sp = t["spectra"].as_table()) {
    r.energy_edges_J = read_array(*sp, "energy_edges_J");
    r.energy_fraction = read_array(*sp, "energy_fraction");
    r.angle_edges_deg = read_array(*sp, "angle_edges_deg");
    r.angle_dissipation_fraction = read_array(*sp, "angle_dissipation_fraction");
  }
  return r;
}

double estimated_cost_s(const Cell& c) {
  // Only an order for the scheduler, from the 12 paper cells on this machine (docs/performance.md):
  // the soft engine costs about 25 ns a ball-step; the event engine about 1.4e-3 s per simulated
  // second times N^1.34 (its events per ball grow with the bed's density).
  const Scene& s = c.scene;
  const double n = static_cast<double>(s.balls.count);
  if (c.engine == EngineKind::soft) {
    const double k1 = scene_k1(s);
    const double dt = soft_time_step(s.balls.ball_mass_kg(), k1, s.material.restitution, s.soft.steps_per_contact);
    return 25e-9 * n * s.run.duration_s / dt;
  }
  return 1.4e-3 * std::pow(n, 1.34) * s.run.duration_s;
}

std::vector<std::optional<CellResult>> run_cells(const std::vector<Cell>& cells, const RunnerOptions& opts) {
  fs::create_directories(fs::path(opts.out_dir) / "cells");
  std::vector<std::optional<CellResult>> results(cells.size());
  std::vector<std::size_t> todo;
  std::size_t mine = 0;
  for (const Cell& c : cells) {
    if (static_cast<int>(c.index % static_cast<std::size_t>(opts.shard_n)) != opts.shard_k - 1) continue;
    ++mine;
    auto r = load_cell_result(opts.out_dir, c);
    if (r && opts.keep_impacts && !r->impacts_kept) r.reset();  // asked for the impact table it does not have: run again
    if (r) {
      // A study killed between a cell's end and its record leaves a checkpoint behind.
      std::error_code ignored;
      fs::remove(checkpoint_path_for(r->h5_path), ignored);
      results[c.index] = std::move(r);
    } else {
      todo.push_back(c.index);
    }
  }
  // The dearest cells first, so that the last cells to finish are short ones and every core
  // stays busy to the end (results go by cell index: the order changes no output).
  std::vector<double> cost(cells.size(), 0.0);
  for (std::size_t k : todo) cost[k] = estimated_cost_s(cells[k]);
  std::stable_sort(todo.begin(), todo.end(), [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
  if (opts.progress)
    std::fprintf(stderr, "study: %zu cells in this shard, %zu reused, %zu to run (the dearest first)\n", mine, mine - todo.size(),
                 todo.size());
  const int jobs = std::max(1, opts.jobs > 0 ? opts.jobs : static_cast<int>(std::thread::hardware_concurrency()));
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  std::vector<std::string> errors;
  std::size_t done = 0;
  const auto start = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (;;) {
      const std::size_t k = next++;
      if (k >= todo.size()) return;
      const Cell& c = cells[todo[k]];
      const auto t0 = std::chrono::steady_clock::now();
      try {
        CellResult r = run_one(c, opts.out_dir, opts.checkpoint_every_s, opts.keep_impacts);
        write_record(cell_record_path(opts.out_dir, c), c, r);
        std::lock_guard<std::mutex> lock(mu);
        ++done;
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const double eta = el / static_cast<double>(done) * static_cast<double>(todo.size() - done);
        if (opts.progress) {
          const int width = 24, fill = static_cast<int>(width * done / todo.size());
          char resumed[48] = "";
          if (std::isfinite(r.resumed_from_s)) std::snprintf(resumed, sizeof resumed, ", resumed at t = %.3g s", r.resumed_from_s);
          std::fprintf(stderr, "  [%.*s%.*s] %zu/%zu  %-40s E_d = %.4g W  (%.1f s%s)  ETA %s\n", fill,
                       "########################", width - fill, "........................", done, todo.size(),
                       c.label.c_str(), r.summary.E_d_W,
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), resumed, duration(eta).c_str());
        }
        results[c.index] = std::move(r);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu);
        ++done;
        errors.push_back(c.label + ": " + e.what());
        if (opts.progress) std::fprintf(stderr, "  cell %s FAILED: %s\n", c.label.c_str(), e.what());
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::min<int>(jobs, static_cast<int>(todo.size())); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (!errors.empty()) {
    std::string msg = std::to_string(errors.size()) + " cell(s) failed:";
    for (const auto& e : errors) msg += "\n  " + e;
    throw std::runtime_error(msg);
  }
  return results;
}

}  // namespace millsim::compare

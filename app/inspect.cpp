#include "app/inspect.hpp"

#include "compare/plots.hpp"
#include "core/scene_loader.hpp"
#include "io/checkpoint_file.hpp"
#include "io/run_file.hpp"
#include "run/run_summary.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <span>

namespace millsim {

std::string rough_duration(double s) {
  char b[32];
  if (s < 1) std::snprintf(b, sizeof b, "under a second");
  else if (s < 120) std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 7200) std::snprintf(b, sizeof b, "%.0f min", s / 60);
  else if (s < 3 * 86400) std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  else std::snprintf(b, sizeof b, "%.3g days", s / 86400);
  return b;
}

CostEstimate estimate_cost(EngineKind kind, const Engine& engine, const Scene& scene, double t_from, double frames_every_s) {
  CostEstimate c;
  const double span_s = scene.run.duration_s - t_from;
  const double n = static_cast<double>(scene.balls.count);
  char b[96];
  if (kind == EngineKind::soft) {
    double dt = 0;
    for (const auto& [k, v] : engine.numerical_settings())
      if (k == "dt_s") dt = v;
    const double steps = dt > 0 ? span_s / dt : 0;
    c.wall_s = steps * std::max(n, 10.0) * 3e-8;
    std::snprintf(b, sizeof b, "%.3g steps of %.0f balls at about 30 ns a ball-step", steps, n);
  } else {
    const double probe_s = std::min(0.01, scene.run.duration_s);
    auto probe = make_engine(kind, scene);
    struct Discard final : ImpactSink {
      void consume(std::span<const Impact>) override {}
    } discard;
    const auto start = std::chrono::steady_clock::now();
    probe->advance_to(probe_s, discard);
    const double probe_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    c.wall_s = probe_wall * span_s / probe_s;
    std::snprintf(b, sizeof b, "%.3g events in its first %g s", static_cast<double>(probe->counters().events), probe_s);
  }
  c.how = b;
  if (frames_every_s > 0) {
    c.frames = span_s / frames_every_s;
    c.frame_bytes = c.frames * (n * 72 + 66 * 24 + 96);  // 9 doubles a ball, the vial mesh, time and pose
  }
  return c;
}

namespace {

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", x);
  return b;
}

/// The summary's number `key` (NaN when absent or text).
double value(const ValueList& v, const std::string& key) {
  const Value* x = v.find(key);
  if (!x) return NAN;
  if (auto d = std::get_if<double>(x)) return *d;
  if (auto n = std::get_if<long long>(x)) return static_cast<double>(*n);
  return NAN;
}

void print_headline(const ValueList& s) {
  auto v = [&](const char* k) { return value(s, k); };
  const double t_end = v("simulated_s"), window = v("measured_s");
  std::cout << "  E_d = " << num(v("E_d_W")) << " ± " << num(v("E_d_stderr_W")) << " W over the window " << num(t_end - window)
            << " to " << num(t_end) << " s (± one standard error, from block averages)\n"
            << "    head-on " << num(v("E_d_head_on_W")) << " W (" << num(100 * v("head_on_dissipation_share")) << " ± "
            << num(100 * v("head_on_dissipation_share_stderr")) << " % of E_d), glancing " << num(v("E_d_glancing_W"))
            << " W; ball-ball " << num(v("E_d_ball_ball_W")) << " W, ball-wall " << num(v("E_d_ball_wall_W")) << " W\n"
            << "  in the users' words: specific power " << num(v("specific_power_balls_W_per_kg")) << " W per kg of balls, "
            << num(v("specific_power_powder_W_per_g")) << " W per g of powder; energy dose "
            << num(v("energy_dose_per_hour_J_per_g")) << " J/g per hour of milling"
            << (std::isnan(v("energy_dose_J_per_g"))
                    ? std::string()
                    : ", " + num(v("energy_dose_J_per_g")) + " J/g over " + num(v("milling_time_s") / 60) + " min")
            << "\n"
            << "  collision rate (stress frequency) = " << num(v("collision_rate_per_s")) << " ± " << num(v("collision_rate_stderr_per_s"))
            << " 1/s of real impacts (normal approach >= " << num(1e3 * v("real_impact_speed_m_s")) << " mm/s; "
            << num(v("impacts")) << " in the window, " << num(v("impacts_below_real_speed"))
            << " slower contacts not counted; flagged at any speed: " << num(v("impacts_flagged_tc_elastic")) << " TC-elastic, "
            << num(v("impacts_flagged_reload")) << " reloads)\n"
            << "  mean energy per impact (mean stress energy) = " << num(v("mean_impact_energy_J")) << " ± "
            << num(v("mean_impact_energy_stderr_J")) << " J; its distribution over impacts (the stress-energy distribution) is "
            << "/spectra/energy\n"
            << "  ledger over the window: wall work " << num(v("ledger_wall_work_J")) << " J = Δkinetic "
            << num(v("ledger_delta_kinetic_J")) << " + Δrotational " << num(v("ledger_delta_rotational_J")) << " + Δpotential "
            << num(v("ledger_delta_potential_J")) << " + dissipated " << num(v("ledger_dissipated_J")) << " + stored "
            << num(v("ledger_stored_J")) << " J; residual " << num(v("ledger_residual_J")) << " J ("
            << num(v("ledger_residual_rel")) << " of the wall work)\n";
}

void print_settings(const ValueList& s) {
  std::cout << "  engine settings and counters:";
  int k = 0;
  for (const auto& [key, x] : s.items) {
    if (is_summary_field(key)) continue;
    std::cout << (k++ % 3 == 0 ? "\n    " : ", ") << key << " "
              << (std::holds_alternative<std::string>(x) ? std::get<std::string>(x) : num(value(s, key)));
  }
  std::cout << "\n";
}

}  // namespace

int cmd_info(const std::string& path) {
  RunFileInfo f;
  try {
    f = read_run_file_info(path);
  } catch (const std::runtime_error& e) {
    throw ConfigError(e.what());
  }
  const RunAttributes& a = f.attrs;
  std::cout << path << ": a run of engine " << a.identity.engine << ", millsim " << a.identity.version;
  if (!a.commit.empty()) std::cout << " (commit " << a.commit << ", " << a.compiler << ")";
  std::cout << ", started " << a.start_time_utc << ", seed " << a.seed << "\n";
  const ValueList& s = f.summary;
  if (!s.items.empty())
    std::cout << "  " << num(value(s, "n_balls")) << " balls of " << num(value(s, "ball_diameter_mm")) << " mm ("
              << num(value(s, "total_ball_mass_g")) << " g), powder " << num(value(s, "powder_mass_g")) << " g (C_R "
              << num(value(s, "charge_ratio")) << "), restitution " << num(value(s, "restitution")) << ", friction "
              << num(value(s, "friction")) << "\n";
  if (f.attrs.impacts_kept)
    std::cout << "  the file holds " << f.impacts << " impacts (real and flagged, warm-up included) and " << f.frames << " frames\n";
  else
    std::cout << "  the impacts were tallied but not stored (a study cell run without --keep-impacts); the file holds " << f.frames
              << " frames\n";
  if (!f.failure.items.empty()) {
    std::cout << "  the run FAILED:";
    for (const auto& [key, x] : f.failure.items)
      std::cout << "\n    " << key << " " << (std::holds_alternative<std::string>(x) ? std::get<std::string>(x) : num(value(f.failure, key)));
    std::cout << "\n";
  }
  if (s.items.empty()) {
    const bool ckpt = std::filesystem::exists(checkpoint_path_for(path));
    std::cout << "  no summary: the run did not finish (killed, or still running); its impacts up to the last flush are "
                 "readable"
              << (ckpt ? "; `millsim run --resume " + path + "` continues it from its checkpoint" : "; it left no checkpoint") << "\n";
    return 0;
  }
  if (!std::isnan(value(s, "interrupted_at_s")))
    std::cout << "  interrupted at t = " << num(value(s, "interrupted_at_s")) << " s: the summary covers the window simulated\n";
  print_headline(s);
  print_settings(s);
  return 0;
}

int print_check(const Scene& scene, const std::vector<EngineKind>& kinds, double frames_every_s,
                const std::vector<std::string>& warnings) {
  std::cout << "# the resolved scene (every default filled in; the units are in the keys)\n" << scene_to_toml(scene) << "\n";
  for (const std::string& w : warnings) std::cout << "warning: " << w << "\n";
  int rc = 0;
  for (EngineKind kind : kinds) {
    std::cout << "engine " << engine_name(kind) << ": ";
    try {
      for (const std::string& w : validate_scene(kind, scene)) std::cout << "\n  warning: " << w;
      auto engine = make_engine(kind, scene);  // places the balls: an impossible load fails here
      const CostEstimate c = estimate_cost(kind, *engine, scene, 0.0, frames_every_s);
      std::cout << "can run it; " << scene.balls.count << " balls, " << num(scene.run.duration_s) << " s simulated, about "
                << rough_duration(c.wall_s) << " of wall time (" << c.how << ")";
      if (c.frames > 0) std::cout << "; " << num(c.frames) << " frames, about " << num(c.frame_bytes / 1e6) << " MB";
      std::cout << "\n";
    } catch (const std::exception& e) {
      std::cout << "cannot run it: " << e.what() << "\n";
      rc = 2;
    }
  }
  return rc;
}

int list_scenes() {
  namespace fs = std::filesystem;
  const std::string dir = compare::share_dir("configs");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::cout << "shipped scenes and studies in " << dir << " (keys: " << dir << "/README.md)\n";
  for (const fs::path& p : files) {
    std::ifstream in(p);
    std::string line, first, kind = "scene";
    while (std::getline(in, line)) {
      if (first.empty() && line.rfind("# ", 0) == 0) first = line.substr(2);
      if (line.rfind("[study]", 0) == 0) kind = "study";
    }
    std::printf("  %-24s %-5s %s\n", p.filename().c_str(), kind.c_str(), first.c_str());
  }
  return 0;
}

}  // namespace millsim

#include "compare/tradeoff.hpp"
#include "engines/make_engine.hpp"

#include "compare/plots.hpp"
#include "run/driver.hpp"
#include "core/scene_loader.hpp"
#include "millsim/version.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace millsim::compare {

namespace {

std::string g(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}
std::string pct(double x, const char* format = "%+.2f") {
  char b[32];
  std::snprintf(b, sizeof b, format, 100 * x);
  return b;
}

}  // namespace

std::string NumericalSetting::label() const {
  if (engine == EngineKind::soft)
    return "soft n=" + g(steps_per_contact) + (stiffness_scale != 1 ? " K1x" + g(stiffness_scale) : "");
  const std::string window = std::isinf(tc_scale) ? " no window" : " tc x" + g(tc_scale);
  return std::string("event ") + tc_rule_name(tc_rule) + window + " tol " + g(root_tolerance);
}

std::vector<std::string> NumericalSetting::overrides() const {
  char b[96];
  std::vector<std::string> o;
  if (engine == EngineKind::soft) {
    std::snprintf(b, sizeof b, "soft_sphere.steps_per_contact=%.17g", steps_per_contact), o.push_back(b);
    std::snprintf(b, sizeof b, "soft_sphere.stiffness_scale=%.17g", stiffness_scale), o.push_back(b);
  } else {
    // t_c = tc_scale x the contact duration; 0 is the TC model off (docs/model.md §5.5).
    o.push_back(tc_scale > 0 ? "event_driven.tc_model=true" : "event_driven.tc_model=false");
    o.push_back(std::string("event_driven.tc_rule=") + tc_rule_name(tc_rule));
    std::snprintf(b, sizeof b, "event_driven.tc_scale=%.17g", tc_scale), o.push_back(b);
    std::snprintf(b, sizeof b, "event_driven.root_tolerance=%.17g", root_tolerance), o.push_back(b);
  }
  return o;
}

NumericalSetting parse_setting(const std::string& spec) {
  const auto colon = spec.find(':');
  NumericalSetting s;
  try {
    s.engine = parse_engine_kind(spec.substr(0, colon));
  } catch (const std::invalid_argument&) {
    throw ConfigError("setting \"" + spec + "\": the engine before ':' must be soft or event");
  }
  if (colon == std::string::npos) return s;
  std::stringstream rest(spec.substr(colon + 1));
  std::string item;
  bool tc_given = false;
  while (std::getline(rest, item, ',')) {
    const auto eq = item.find('=');
    const std::string key = item.substr(0, eq);
    if (s.engine == EngineKind::event && key == "rule") {
      if (eq == std::string::npos || !parse_tc_rule(item.substr(eq + 1), s.tc_rule))
        throw ConfigError("setting \"" + spec + "\": \"" + item + "\" must be rule=pair or rule=ball");
      continue;
    }
    double value = NAN;
    if (eq != std::string::npos) {
      const std::string text = item.substr(eq + 1);
      std::size_t used = 0;
      try {
        value = std::stod(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      // inf only as the pair rule's window (no window, its default): the scene loader refuses
      // it for the ball rule and names the key.
      if (used != text.size() || !(std::isfinite(value) || (key == "tc" && value == INFINITY))) value = NAN;
    }
    if (std::isnan(value))
      throw ConfigError("setting \"" + spec + "\": \"" + item + "\" must be key=number");
    const bool soft = s.engine == EngineKind::soft;
    if (soft && key == "n") s.steps_per_contact = value;
    else if (soft && key == "k_scale") s.stiffness_scale = value;
    else if (!soft && key == "tc") s.tc_scale = value, tc_given = true;
    else if (!soft && key == "tol") s.root_tolerance = value;
    else
      throw ConfigError("setting \"" + spec + "\": unknown key \"" + key +
                        "\" (soft takes n and k_scale, event takes rule, tc and tol)");
  }
  if (!tc_given) s.tc_scale = default_tc_scale(s.tc_rule);  // the loader's default for the rule
  return s;
}

std::vector<NumericalSetting> default_ladder() {
  std::vector<NumericalSetting> l;
  for (double n : {10, 15, 20, 30, 40, 60, 100, 200}) l.push_back({EngineKind::soft, n, 1, 1, 1e-9});
  for (double k : {0.01, 0.1}) l.push_back({EngineKind::soft, 40, k, 1, 1e-9});
  // The event engine: the TC model as first shipped (per ball, t_c x1), then the pair rule
  // (docs/model.md §5.6) over its window, TC off (collapses in a bed) to none (the default),
  // and two root tolerances at the default.
  l.push_back({EngineKind::event, 40, 1, 1.0, 1e-9, TcRule::ball});
  for (double tc : {0.0, 1.0, 3.0, 10.0, 30.0, double(INFINITY)}) l.push_back({EngineKind::event, 40, 1, tc, 1e-9, TcRule::pair});
  for (double tol : {1e-6, 1e-12}) l.push_back({EngineKind::event, 40, 1, INFINITY, tol, TcRule::pair});
  return l;
}

TradeoffRow row_from_summary(const NumericalSetting& s, const RunSummary& m) {
  TradeoffRow r;
  r.setting = s;
  r.ok = true;
  r.wall_s = m.wall_time_s;
  r.work_units = static_cast<double>(s.engine == EngineKind::soft ? m.steps : m.events);
  r.E_d_W = m.E_d_W;
  r.E_d_stderr_W = m.E_d_stderr_W;
  r.E_d_head_on_W = m.E_d_head_on_W;
  r.collision_rate_per_s = m.collision_rate_per_s;
  r.mean_impact_energy_J = m.mean_impact_energy_J;
  r.ledger_residual_rel = m.ledger_residual_rel;
  return r;
}

void compare_with_reference(TradeoffRow& row, const TradeoffRow& ref) {
  auto rel = [](double x, double x_ref) { return (x - x_ref) / x_ref; };
  row.err_E_d = rel(row.E_d_W, ref.E_d_W);
  row.err_head_on = rel(row.E_d_head_on_W, ref.E_d_head_on_W);
  row.err_collision_rate = rel(row.collision_rate_per_s, ref.collision_rate_per_s);
  row.err_mean_impact_energy = rel(row.mean_impact_energy_J, ref.mean_impact_energy_J);
  // The reference compared with itself has no difference and no uncertainty of a difference.
  row.sigma_E_d = row.setting == ref.setting ? 0.0 : std::hypot(row.E_d_stderr_W, ref.E_d_stderr_W) / ref.E_d_W;
}

std::optional<TradeoffRow> cheapest_within(const std::vector<TradeoffRow>& rows, const NumericalSetting& ref,
                                           double tolerance, std::optional<EngineKind> engine) {
  std::optional<TradeoffRow> best;
  for (const TradeoffRow& r : rows)
    if (r.ok && !(r.setting == ref) && (!engine || r.setting.engine == *engine) && std::fabs(r.err_E_d) <= tolerance &&
        (!best || r.wall_s < best->wall_s))
      best = r;
  return best;
}

namespace {

TradeoffRow run_setting(const std::string& scene_path, const std::vector<std::string>& base, const NumericalSetting& s,
                        double budget_s, bool quiet) {
  std::vector<std::string> overrides = base;
  for (auto& o : s.overrides()) overrides.push_back(o);
  const LoadedScene loaded = load_scene_file(scene_path, overrides);
  if (!quiet) std::cerr << "  " << s.label() << " ... " << std::flush;
  RunOptions opts;
  opts.max_wall_s = budget_s;
  try {
    auto engine = make_engine(s.engine, loaded.scene);
    const RunOutcome out = run_engine(*engine, loaded.scene, opts, nullptr);
    TradeoffRow r = row_from_summary(s, out.summary);
    if (!quiet) std::cerr << g(r.wall_s) << " s, E_d = " << g(r.E_d_W) << " W\n";
    return r;
  } catch (const ConfigError&) {
    throw;  // a bad scene is the user's error, not a result of the setting
  } catch (const std::exception& e) {
    if (!quiet) std::cerr << "failed: " << e.what() << "\n";
    TradeoffRow r;
    r.setting = s;
    r.failure = e.what();
    return r;
  }
}

std::string sentence(const std::vector<TradeoffRow>& rows, const TradeoffRow& ref, double tol) {
  const auto best = cheapest_within(rows, ref.setting, tol);
  std::ostringstream o;
  o << "For this scene, an E_d within " << g(100 * tol) << " % of the reference ";
  if (!best) return o.str() + "takes the reference itself (" + ref.setting.label() + ", " + g(ref.wall_s) + " s).";
  o << "costs " << g(best->wall_s) << " s with engine " << engine_name(best->setting.engine) << " (" << best->setting.label()
    << ", off by " << pct(best->err_E_d) << " %)";
  if (2 * best->sigma_E_d > tol)
    o << "; the statistical uncertainty of that difference is " << pct(best->sigma_E_d, "%.2f")
      << " %, so a longer window is needed to resolve this tolerance";
  return o.str() + ".";
}

void write_csv(const std::string& path, const std::vector<TradeoffRow>& rows) {
  std::ofstream f(path);
  f << "engine,setting,steps_per_contact,stiffness_scale,tc_rule,tc_scale,root_tolerance,ok,wall_s,steps_or_events,E_d_W,"
       "E_d_stderr_W,E_d_head_on_W,collision_rate_per_s,mean_impact_energy_J,ledger_residual_rel,err_E_d,sigma_E_d,"
       "err_head_on,err_collision_rate,err_mean_impact_energy,significant,failure\n";
  f.precision(10);
  for (const TradeoffRow& r : rows) {
    const NumericalSetting& s = r.setting;
    std::string fail = r.failure;
    for (char& c : fail)
      if (c == '"') c = '\'';
    f << engine_name(s.engine) << ",\"" << s.label() << "\"," << s.steps_per_contact << ',' << s.stiffness_scale << ','
      << (s.engine == EngineKind::soft ? "" : tc_rule_name(s.tc_rule)) << ',' << s.tc_scale << ',' << s.root_tolerance << ',' << (r.ok ? 1 : 0) << ',' << r.wall_s << ',' << r.work_units << ','
      << r.E_d_W << ',' << r.E_d_stderr_W << ',' << r.E_d_head_on_W << ',' << r.collision_rate_per_s << ','
      << r.mean_impact_energy_J << ',' << r.ledger_residual_rel << ',' << r.err_E_d << ',' << r.sigma_E_d << ','
      << r.err_head_on << ',' << r.err_collision_rate << ',' << r.err_mean_impact_energy << ','
      << (r.ok && r.significant() ? 1 : 0) << ",\"" << fail << "\"\n";
  }
}

void write_md(const std::string& path, const TradeoffCommand& a, const Scene& scene, const std::vector<TradeoffRow>& rows,
              const TradeoffRow& ref, const std::vector<std::string>& sentences) {
  std::ofstream f(path);
  f << "# Speed versus accuracy: " << a.scene << "\n\n"
    << "millsim " << kVersion << ", " << scene.balls.count << " balls of " << g(2e3 * scene.balls.radius_m) << " mm ("
    << g(1e3 * scene.balls.total_mass_kg()) << " g), window " << g(scene.run.warmup_s) << "–" << g(scene.run.duration_s)
    << " s, seed " << scene.run.seed << ". Reference: **" << ref.setting.label() << "**, E_d = " << g(ref.E_d_W) << " ± "
    << g(ref.E_d_stderr_W) << " W (block-average standard error, " << pct(ref.E_d_stderr_W / ref.E_d_W, "%.2f")
    << " %).\n\nEvery setting runs the same scene, seed and window, one after the other. A chaotic many-ball "
       "system follows a different trajectory under every setting, so part of each difference is statistical: "
       "σ is the combined standard error of the difference, and a difference beyond 2σ is marked real.\n\n";
  for (const auto& s : sentences) f << "- " << s << "\n";
  f << "\n| setting | wall s | steps/events | E_d W | ΔE_d % | σ % | real? | Δ head-on % | Δ coll. freq. % | "
       "Δ mean impact energy % | ledger residual |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const TradeoffRow& r : rows) {
    if (!r.ok) {
      f << "| " << r.setting.label() << " | failed: " << r.failure << " |||||||||\n";
      continue;
    }
    f << "| " << r.setting.label() << (r.setting == ref.setting ? " (reference)" : "") << " | " << g(r.wall_s) << " | "
      << g(r.work_units) << " | " << g(r.E_d_W) << " | " << pct(r.err_E_d) << " | " << pct(r.sigma_E_d, "%.2f") << " | "
      << (r.significant() ? "yes" : "no") << " | " << pct(r.err_head_on) << " | " << pct(r.err_collision_rate) << " | "
      << pct(r.err_mean_impact_energy) << " | " << g(r.ledger_residual_rel) << " |\n";
  }
  f << "\nFigure: `tradeoff_pareto.png` (|ΔE_d| against wall time, log-log, each point labelled).\n";
}

}  // namespace

int run_tradeoff(const TradeoffCommand& a) {
  std::vector<NumericalSetting> ladder;
  if (a.settings.empty()) ladder = default_ladder();
  for (const auto& s : a.settings) ladder.push_back(parse_setting(s));
  const NumericalSetting ref_setting = parse_setting(a.reference);
  if (!(a.budget_s > 0)) throw ConfigError("--budget must be > 0 s (got " + g(a.budget_s) + ")");

  std::vector<std::string> base = a.sets;
  for (auto& w : window_overrides(a.duration, a.warmup)) base.push_back(w);
  const LoadedScene loaded = load_scene_file(a.scene, base);  // validate before any run
  for (const auto& w : loaded.warnings) std::cerr << "warning: " << w << "\n";
  const std::string dir =
      a.output.empty() ? "out/tradeoff_" + std::filesystem::path(a.scene).stem().string() : a.output;
  std::filesystem::create_directories(dir);

  if (!a.quiet)
    std::cerr << "millsim tradeoff: " << loaded.scene.balls.count << " balls, window " << loaded.scene.run.warmup_s << "–"
              << loaded.scene.run.duration_s << " s; reference " << ref_setting.label() << ", then " << ladder.size()
              << " settings, one at a time\n";
  const TradeoffRow ref = run_setting(a.scene, base, ref_setting, a.budget_s, a.quiet);
  if (!ref.ok) throw std::runtime_error("the reference run (" + ref_setting.label() + ") failed: " + ref.failure);
  std::vector<TradeoffRow> rows;
  for (const NumericalSetting& s : ladder) rows.push_back(s == ref_setting ? ref : run_setting(a.scene, base, s, a.budget_s, a.quiet));
  if (std::find(ladder.begin(), ladder.end(), ref_setting) == ladder.end()) rows.insert(rows.begin(), ref);
  for (TradeoffRow& r : rows)
    if (r.ok) compare_with_reference(r, ref);

  std::vector<std::string> sentences;
  for (double tol : {0.01, 0.02, 0.05}) sentences.push_back(sentence(rows, ref, tol));
  for (EngineKind e : {EngineKind::soft, EngineKind::event}) {
    const auto best = cheapest_within(rows, ref.setting, 0.02, e);
    sentences.push_back(std::string("Cheapest ") + engine_name(e) + " setting within 2 %: " +
                        (best ? best->setting.label() + " (" + g(best->wall_s) + " s, " + pct(best->err_E_d) + " %)"
                              : std::string("none")) + ".");
  }
  write_csv(dir + "/tradeoff.csv", rows);
  write_md(dir + "/tradeoff.md", a, loaded.scene, rows, ref, sentences);
  if (!a.no_plots) draw_figures("plot_tradeoff.py", dir);
  if (!a.quiet) {
    for (const auto& s : sentences) std::cout << s << "\n";
    std::cout << "Table: " << dir << "/tradeoff.md, " << dir << "/tradeoff.csv; figure: " << dir << "/tradeoff_pareto.png\n";
  }
  return 0;
}

}  // namespace millsim::compare

#include "compare/study.hpp"

#include "core/placement.hpp"
#include "core/vial_motion.hpp"
#include "engines/make_engine.hpp"

#include "core/scene_loader.hpp"
#include "core/toml_reader.hpp"
#include "millsim/version.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace millsim::compare {

using config::LoadContext;
using config::TableReader;

std::string stable_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

namespace {

/// [[study.reading]] (or in quick mode [[study.quick.reading]], which replaces them) in `from`: a
/// scene, its overrides, and optionally its own engines, window and restitution model; what a
/// reading does not give is the study's (`study`, and `--engines` in `engines_flag`, which
/// replaces every reading's list).
std::vector<Reading> read_readings(const TableReader& from, const char* section, const LoadContext& ctx,
                                   const std::filesystem::path& dir, const std::vector<std::string>& engines_flag,
                                   bool has_powders, const Study& study) {
  const toml::array* arr = from.node("reading")->as_array();
  if (!arr || !arr->is_array_of_tables() || arr->empty())
    from.fail("reading", std::string("must be written as [[") + section + ".reading]] tables");
  std::vector<Reading> out;
  for (std::size_t k = 0; k < arr->size(); ++k) {
    TableReader rr(arr->get(k)->as_table(), std::string(section) + ".reading[" + std::to_string(k) + "]", ctx,
                   {"name", "scene", "set", "engines", "duration_s", "warmup_s", "restitution_model", "findings"});
    Reading rd;
    rd.name = rr.string("name").value_or("reading" + std::to_string(k));
    const auto scene = rr.string("scene");
    if (!scene) rr.fail("scene", "is missing: give the base scene file (relative to the study file)");
    rd.scene_path = (dir / *scene).string();
    rd.sets = rr.strings("set").value_or(std::vector<std::string>{});
    rd.where = rr.at(rr.has("set") ? "set" : "scene");
    if (auto es = rr.strings("engines")) {
      if (engines_flag.empty()) {  // --engines replaces every reading's list
        for (const auto& e : *es) {
          try {
            rd.engines.push_back(parse_engine_kind(e));
          } catch (const std::invalid_argument& err) {
            throw ConfigError(rr.at("engines") + ": " + err.what());
          }
        }
        if (rd.engines.empty()) rr.fail("engines", "must name at least one engine");
      }
    }
    if (rr.has("duration_s") != rr.has("warmup_s"))
      rr.fail(rr.has("duration_s") ? "duration_s" : "warmup_s", "and its partner go together: a reading's window needs duration_s and warmup_s");
    rd.duration_s = rr.number("duration_s", 0.0);
    rd.warmup_s = rr.number("warmup_s", 0.0);
    if (rd.warmup_s < 0) rr.fail("warmup_s", "must be >= 0");
    if (rr.has("duration_s") && rd.duration_s <= rd.warmup_s) rr.fail("duration_s", "must be longer than warmup_s");
    rd.restitution_model = study.restitution_model;
    if (auto m = rr.string("restitution_model")) {
      if (*m != "fixed" && *m != "coverage") rr.fail("restitution_model", "must be \"fixed\" or \"coverage\" (got \"" + *m + "\")");
      if (*m == "coverage" && !has_powders)
        rr.fail("restitution_model", "= \"coverage\" needs the study's powder_masses_g (coverage ~ m_p / ball surface)");
      rd.restitution_model = *m == "coverage" ? RestitutionModel::coverage : RestitutionModel::fixed;
    }
    rd.findings = rr.boolean("findings").value_or(true);
    out.push_back(rd);
  }
  return out;
}

}  // namespace

namespace {

toml::table parse_study_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the study file");
  std::ostringstream buf;
  buf << in.rdbuf();
  try {
    return toml::parse(buf.str(), path);
  } catch (const toml::parse_error& e) {
    throw ConfigError(path + ":" + std::to_string(e.source().begin.line) + ": not valid TOML: " + std::string(e.description()));
  }
}

/// A list of seeds (whole numbers >= 0) under `key`, if given.
std::optional<std::vector<std::uint64_t>> read_seeds(const TableReader& r, const char* key) {
  const auto numbers = r.numbers(key);
  if (!numbers) return std::nullopt;
  std::vector<std::uint64_t> seeds;
  for (double seed : *numbers) {
    if (seed < 0 || seed != std::floor(seed)) r.fail(key, "must hold whole numbers >= 0");
    seeds.push_back(static_cast<std::uint64_t>(seed));
  }
  return seeds;
}

/// The grid: engines (those of the command line if given), diameters, loads (C_R x m_p, or
/// total masses) and seeds. Returns whether powder masses were given.
bool read_grid(const TableReader& r, const std::vector<std::string>& engines, Study& s) {
  for (const auto& e : engines.empty() ? r.strings("engines").value_or(std::vector<std::string>{"soft", "event"}) : engines) {
    try {
      s.engines.push_back(parse_engine_kind(e));
    } catch (const std::invalid_argument& err) {
      throw ConfigError(r.at("engines") + ": " + err.what());
    }
  }
  s.diameters_mm = r.numbers("diameters_mm").value_or(std::vector<double>{});
  if (s.diameters_mm.empty()) r.fail("diameters_mm", "is missing: give the ball diameters, e.g. [2.36, 4.76]");
  for (double d : s.diameters_mm)
    if (d <= 0) r.fail("diameters_mm", "must hold positive diameters");
  const auto powders = r.numbers("powder_masses_g");
  const auto ratios = r.numbers("charge_ratios");
  const auto masses = r.numbers("total_masses_g");
  if (ratios.has_value() == masses.has_value())
    throw ConfigError(r.at("diameters_mm") + ": [study] needs exactly one of charge_ratios (with powder_masses_g) or total_masses_g");
  if (ratios && !powders) r.fail("charge_ratios", "needs powder_masses_g: m_b = C_R x m_p");
  for (double mp : powders.value_or(std::vector<double>{0.0})) {
    if (mp < 0) r.fail("powder_masses_g", "must hold masses >= 0");
    for (double x : ratios ? *ratios : *masses) {
      if (x <= 0) r.fail(ratios ? "charge_ratios" : "total_masses_g", "must hold positive values");
      s.loads.push_back({ratios ? x * mp : x, mp});
    }
  }
  s.seeds = read_seeds(r, "seeds").value_or(std::vector<std::uint64_t>{1});
  return powders.has_value();
}

/// The window, the verdicts' tolerance, the grid's cap and the checkpoints.
void read_run_settings(const TableReader& r, Study& s) {
  s.duration_s = r.number("duration_s", s.duration_s);
  s.warmup_s = r.number("warmup_s", s.warmup_s);
  s.tolerance = r.number("proportionality_tolerance", 0.1);
  if (s.tolerance <= 0) r.fail("proportionality_tolerance", "must be > 0");
  s.max_cells = static_cast<std::size_t>(r.integer("max_cells").value_or(100000));
  s.checkpoint_every_s = r.number("checkpoint_every_s", s.checkpoint_every_s);
  if (s.checkpoint_every_s < 0) r.fail("checkpoint_every_s", "must be >= 0 (0: no checkpoints)");
  s.figures = r.string("figures").value_or(s.figures);
  if (s.figures != "plot_study.py" && s.figures != "plot_knob.py")
    r.fail("figures", "must be \"plot_study.py\" (the paper's figures) or \"plot_knob.py\" (a mill against its knobs), got \"" +
                          s.figures + "\"");
}

/// The restitution: fixed, or the coverage model (which needs powder masses), and the coverage
/// model's range, for the study or for a reading that asks for the model.
void read_restitution(const TableReader& r, bool powders, Study& s) {
  const std::string model = r.string("restitution_model").value_or("fixed");
  if (model == "fixed") {
    s.restitution_model = RestitutionModel::fixed;
    s.restitution = r.number("restitution", 0.7);
    if (!(s.restitution > 0 && s.restitution <= 1)) r.fail("restitution", "must be in (0, 1]");
  } else if (model == "coverage") {
    s.restitution_model = RestitutionModel::coverage;
    if (!powders) r.fail("restitution_model", "= \"coverage\" needs powder_masses_g (coverage ~ m_p / ball surface)");
  } else {
    r.fail("restitution_model", "must be \"fixed\" or \"coverage\" (got \"" + model + "\")");
  }
  const auto range = r.numbers("restitution_range").value_or(std::vector<double>{0.5, 0.8});
  if (range.size() != 2 || !(range[0] > 0 && range[0] <= range[1] && range[1] <= 1))
    r.fail("restitution_range", "must be [e_min, e_max] with 0 < e_min <= e_max <= 1");
  s.e_min = range[0], s.e_max = range[1];
}

/// [study.quick] for --quick: its window, diameters, seeds, and readings (its own tables, or
/// the study's readings it names).
void apply_quick(const TableReader& q, const LoadContext& ctx, const std::filesystem::path& dir,
                 const std::vector<std::string>& engines, bool powders, Study& s) {
  s.duration_s = q.number("duration_s", s.duration_s);
  s.warmup_s = q.number("warmup_s", s.warmup_s);
  if (auto d = q.numbers("diameters_mm")) s.diameters_mm = *d;
  if (q.node("reading")) {
    if (q.has("readings")) q.fail("readings", "and [[study.quick.reading]] do not go together: the tables replace the readings");
    s.readings = read_readings(q, "study.quick", ctx, dir, engines, powders, s);
  }
  if (auto names = q.strings("readings")) {
    std::vector<Reading> kept;
    for (const auto& n : *names) {
      bool found = false;
      for (const auto& rd : s.readings)
        if (rd.name == n) kept.push_back(rd), found = true;
      if (!found) q.fail("readings", "names an unknown reading \"" + n + "\"");
    }
    s.readings = kept;
  }
  if (auto seeds = read_seeds(q, "seeds")) s.seeds = *seeds;
}

/// What a reading does not set is the study's; the grid's size against its cap.
void complete_readings(const std::string& path, Study& s) {
  std::size_t n = 0;
  for (Reading& rd : s.readings) {
    if (rd.engines.empty()) rd.engines = s.engines;
    if (rd.duration_s <= 0) rd.duration_s = s.duration_s, rd.warmup_s = s.warmup_s;
    n += rd.engines.size() * s.diameters_mm.size() * s.loads.size() * s.seeds.size();
  }
  if (n > s.max_cells)
    throw ConfigError(path + ": the study grid has " + std::to_string(n) + " cells, more than study.max_cells = " +
                      std::to_string(s.max_cells) + "; shrink the grid or raise max_cells");
}

}  // namespace

Study load_study(const std::string& path, bool quick, const std::vector<std::string>& engines) {
  const toml::table root = parse_study_file(path);
  const LoadContext ctx{path, {}};
  TableReader top(&root, "", ctx, {"study"});
  const toml::table* st = config::subtable(root, "study", path);
  if (!st) throw ConfigError(path + ": the [study] section is missing");
  const std::vector<std::string> keys{"name", "engines", "diameters_mm", "charge_ratios", "powder_masses_g",
                                      "total_masses_g", "seeds", "duration_s", "warmup_s", "proportionality_tolerance",
                                      "restitution", "restitution_model", "restitution_range", "reading", "quick",
                                      "max_cells", "checkpoint_every_s", "figures"};
  TableReader r(st, "study", ctx, keys);
  const toml::table* qt = config::subtable(*st, "quick", path);
  TableReader q(qt, "study.quick", ctx, {"duration_s", "warmup_s", "diameters_mm", "readings", "reading", "seeds"});
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();

  Study s;
  s.source = path;
  s.name = r.string("name").value_or(std::filesystem::path(path).stem().string());
  const bool powders = read_grid(r, engines, s);
  read_run_settings(r, s);
  read_restitution(r, powders, s);
  if (r.node("reading")) s.readings = read_readings(r, "study", ctx, dir, engines, powders, s);
  else r.fail("reading", "is missing: give at least one [[study.reading]] with a scene");
  if (quick && qt) apply_quick(q, ctx, dir, engines, powders, s);
  if (s.duration_s <= s.warmup_s) r.fail("duration_s", "must be longer than warmup_s");
  complete_readings(path, s);
  return s;
}

std::vector<Cell> expand_cells(const Study& s) {
  // Coverage model (docs/model.md §3): coverage ~ m_p / ball surface ~ rho d / (6 C_R); 1/coverage,
  // i.e. C_R / d, is mapped linearly onto [e_min, e_max] across the study.
  double u_min = 1e300, u_max = -1e300;
  for (double d : s.diameters_mm)
    for (const Load& l : s.loads) {
      const double u = l.charge_ratio() / d;
      u_min = std::min(u_min, u), u_max = std::max(u_max, u);
    }
  std::vector<Cell> cells;
  char buf[256];
  for (const Reading& rd : s.readings)
    for (double d : s.diameters_mm)
      for (const Load& l : s.loads)
        for (std::uint64_t seed : s.seeds)
          for (EngineKind eng : rd.engines) {
            double e = s.restitution;
            if (rd.restitution_model == RestitutionModel::coverage)
              e = u_max > u_min ? s.e_min + (s.e_max - s.e_min) * (l.charge_ratio() / d - u_min) / (u_max - u_min)
                                : 0.5 * (s.e_min + s.e_max);
            std::vector<std::string> sets = rd.sets;
            auto num = [&](const char* key, double v) {
              std::snprintf(buf, sizeof buf, "%s=%.17g", key, v);
              sets.push_back(buf);
            };
            num("balls.diameter_mm", d);
            num("balls.total_mass_g", l.ball_mass_g);
            num("powder.mass_g", l.powder_mass_g);
            num("material.restitution", e);
            num("run.duration_s", rd.duration_s);
            num("run.warmup_s", rd.warmup_s);
            sets.push_back("run.seed=" + std::to_string(seed));
            Cell c{cells.size(), rd.name, eng, d, l.ball_mass_g, l.powder_mass_g, e, seed, {}, "", ""};
            // Every cell's scene is built and checked here, before any cell runs: a typo in a
            // reading's set or a load the vial cannot hold is reported against the study file.
            try {
              c.scene = load_scene_file(rd.scene_path, sets).scene;
              validate_scene(eng, c.scene);
              if (seed == s.seeds.front() && eng == rd.engines.front()) place_balls(c.scene, VialMotion(c.scene));
            } catch (const std::exception& err) {
              std::snprintf(buf, sizeof buf, "%g mm balls, m_b = %g g, m_p = %g g, %s engine", d, l.ball_mass_g, l.powder_mass_g,
                            engine_name(eng));
              throw ConfigError(rd.where + " (reading \"" + rd.name + "\", " + buf + "): " + err.what());
            }
            // The engine's model tag in the key: a cell an earlier model computed is run again.
            c.key = stable_hash(std::string("millsim ") + kVersion + "\nengine " + engine_name(eng) + " " +
                                engine_model_tag(eng) + "\n" + scene_to_toml(c.scene));
            std::snprintf(buf, sizeof buf, "%s_%s_d%g_mb%g_mp%g_s%llu", rd.name.c_str(), engine_name(eng), d,
                          l.ball_mass_g, l.powder_mass_g, static_cast<unsigned long long>(seed));
            c.label = buf;
            cells.push_back(std::move(c));
          }
  return cells;
}

}  // namespace millsim::compare

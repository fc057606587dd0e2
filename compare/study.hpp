#pragma once
// A comparison study: a grid of ball sizes x ball loads x readings of the mill's kinematics x
// seeds x engines, each cell a fully resolved scene. Study files are TOML (keys documented in
// configs/README.md, section "Studies").
#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "core/scene.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace millsim::compare {

enum class RestitutionModel { fixed, coverage };

/// One reading of the paper's kinematics: a base scene plus overrides, and where it differs
/// from the study's grid, its own engines, window and restitution model.
struct Reading {
  std::string name;
  std::string scene_path;          ///< resolved against the study file's folder
  std::vector<std::string> sets;   ///< "section.key=value" overrides
  std::string where;  ///< "study.toml:12: study.reading[0]": where the reading is written, for errors
  std::vector<EngineKind> engines; ///< the engines that run it (the study's unless given)
  double duration_s = 0, warmup_s = 0;  ///< its window (the study's unless given)
  RestitutionModel restitution_model = RestitutionModel::fixed;  ///< the study's unless given
  /// false: the reading is there to compare the engines on the same cells; the paper's
  /// findings are not tested on it (a short window for the dearer engine).
  bool findings = true;
};

struct Load {
  double ball_mass_g;    ///< m_b
  double powder_mass_g;  ///< m_p (0: none)
  double charge_ratio() const { return powder_mass_g > 0 ? ball_mass_g / powder_mass_g : 0.0; }
};

struct Study {
  std::string name, source;
  std::vector<Reading> readings;
  std::vector<EngineKind> engines;
  std::vector<double> diameters_mm;
  std::vector<Load> loads;
  std::vector<std::uint64_t> seeds;
  double duration_s = 2.0, warmup_s = 0.5;
  double tolerance = 0.1;  ///< |p - 1| allowed for the verdict "E_d ∝ m_b"
  RestitutionModel restitution_model = RestitutionModel::fixed;
  double restitution = 0.7, e_min = 0.5, e_max = 0.8;
  std::size_t max_cells = 100000;  ///< a grid larger than this is refused
  /// The figures' script in scripts/ that `millsim compare` runs on the study's folder:
  /// plot_study.py (the paper's figures) or plot_knob.py (a mill against its knobs).
  std::string figures = "plot_study.py";
  double checkpoint_every_s = 0.1; ///< each cell checkpoints this often (simulated s), so a killed study resumes mid-cell; 0 = off
};

struct Cell {
  std::size_t index;       ///< position in the study's deterministic cell order
  std::string reading;
  EngineKind engine;
  double diameter_mm, ball_mass_g, powder_mass_g, restitution;
  std::uint64_t seed;
  Scene scene;             ///< fully resolved
  std::string key;         ///< hash of version, engine and resolved scene: identifies a finished cell
  std::string label;       ///< file-name stem
};

/// Load a study; `quick` applies its [study.quick] overrides; a non-empty `engines` replaces the
/// study's engine list. Throws ConfigError with the key, the file and line, and the rule.
Study load_study(const std::string& path, bool quick, const std::vector<std::string>& engines = {});

/// All cells of the study in a fixed order (reading, diameter, load, seed, engine), each scene
/// resolved and validated through the scene loader.
std::vector<Cell> expand_cells(const Study& study);

/// 64-bit FNV-1a, hex: a stable key for a resolved cell.
std::string stable_hash(const std::string& text);

}  // namespace millsim::compare

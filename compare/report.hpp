#pragma once
// The study's report: cells.csv, report.md (proportionality verdicts per engine, cross-engine
// agreement, the paper's findings docs/model.md §9.1-9.4 per reading) and study.h5 (the table and the
// spectra, which scripts/plot_study.py turns into the paper's figures).
#include "compare/fits.hpp"
#include "engines/make_engine.hpp"
#include "compare/runner.hpp"
#include "compare/study.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace millsim::compare {

/// One point of the study: the cells that differ only by seed, averaged.
struct Point {
  std::string reading;
  EngineKind engine;
  double diameter_mm, ball_mass_g, powder_mass_g, restitution;  ///< ball_mass_g: the nominal load
  int n_seeds = 0;
  double n_balls = 0;
  double m_b_g = 0;  ///< the balls placed, number x ball mass [g]: what the fits use
  /// Means over seeds; each error from the replicas (>= 2 seeds) or else the cells' block errors.
  double E_d = 0, E_d_err = 0;                          ///< [W]
  double collision_rate = 0, collision_rate_err = 0;    ///< real impacts [1/s]
  double mean_impact_energy = 0, mean_impact_energy_err = 0;  ///< per real impact [J]
  double head_on_share = 0, head_on_share_err = 0;      ///< head-on share of E_d
  double head_on = 0, glancing = 0, ball_ball = 0, ball_wall = 0, long_contacts = 0;  ///< [W]
  double frac_above_1e5 = 0, frac_above_1e2 = 0;
  double share_80_90 = 0;  ///< share of real impacts at 80-90 deg (NaN without impacts)
  /// Every contact onset, real or slower than the real-impact speed [1/s]; its error is the
  /// real rate's relative error (a weight for the fits, which take their scale from the scatter).
  double onset_rate = 0, onset_rate_err = 0;
};

std::vector<Point> average_over_seeds(const std::vector<Cell>& cells, const std::vector<CellResult>& results);

/// E_d against m_b for one reading and engine (and one size if diameter_mm > 0), weighted by
/// the points' errors.
LogLogFit slope_of(const std::vector<Point>& pts, const std::string& reading, EngineKind engine, double diameter_mm = 0);
/// The collision rate against the number of balls at one size (Fig. 4): of real impacts, or of
/// every contact onset.
LogLogFit rate_slope(const std::vector<Point>& pts, const std::string& reading, EngineKind engine, double diameter_mm, bool onsets);

/// The paper's four findings (docs/model.md §9.1-9.4) for one reading and engine, each a
/// three-way verdict whose text names its parts and their reasons.
struct Findings {
  Verdict v91, v92, v93, v94;
};
Findings findings_of(const Study& study, const std::vector<Point>& pts, const std::string& reading, EngineKind engine);
/// One line per reading and engine: the four verdicts with their reasons, for the terminal.
std::vector<std::string> verdict_lines(const Study& study, const std::vector<Point>& pts);

/// Write cells.csv, report.md and study.h5 into dir; returns the report's text. `study_wall_s`
/// is the wall time the cells took in this command (NaN when the cells were reused or merged).
std::string write_report(const Study& study, const std::vector<Cell>& cells, const std::vector<CellResult>& results,
                         const std::string& dir, double study_wall_s = NAN);

}  // namespace millsim::compare

#pragma once
// `millsim tradeoff`: the speed-versus-accuracy trade of each engine's numerical knobs on one
// scene, measured against a reference run (docs/model.md §4.3, §5.3, §5.5). Every setting runs the
// same scene, seed and window; its E_d, head-on part, collision frequency and mean impact
// energy are compared with the reference's, next to both runs' statistical uncertainty.
#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "run/run_summary.hpp"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace millsim::compare {

/// One numerical setting of one engine. Soft: steps per contact n and the K1 scale; event:
/// the TC rule, its contact time scale (0 = TC off) and the root tolerance relative to the radius.
struct NumericalSetting {
  EngineKind engine = EngineKind::soft;
  double steps_per_contact = 40, stiffness_scale = 1;   // soft
  double tc_scale = default_tc_scale(TcRule::pair), root_tolerance = 1e-9;  // event
  TcRule tc_rule = TcRule::pair;                                             // event
  std::string label() const;                            ///< "soft n=40", "event pair tc x10 tol 1e-9", "event pair no window tol 1e-9"
  std::vector<std::string> overrides() const;           ///< the scene keys it sets (--set form)
  bool operator==(const NumericalSetting&) const = default;
};

/// "soft:n=200", "soft:n=40,k_scale=0.1", "event:tc=1,tol=1e-12", "event:tc=inf", "event:rule=ball"
/// (omitted keys take the defaults above; tc defaults to the rule's, inf (no window) for pair and
/// 1 for ball). Throws ConfigError naming the bad part.
NumericalSetting parse_setting(const std::string& spec);

/// The default ladder: soft n in {10, 15, 20, 30, 40, 60, 100, 200}, soft K1 x {0.01, 0.1} at
/// n = 40; event: the ball rule at TC x 1, the pair rule at TC x {0, 1, 3, 10, 30} and with no
/// window (the default) at tolerance 1e-9, tolerance {1e-6, 1e-12} with no window.
std::vector<NumericalSetting> default_ladder();

struct TradeoffRow {
  NumericalSetting setting;
  bool ok = false;
  std::string failure;   ///< the guard's message when !ok
  double wall_s = 0, work_units = 0;  ///< wall time; steps (soft) or events (event)
  double E_d_W = 0, E_d_stderr_W = 0, E_d_head_on_W = 0, collision_rate_per_s = 0, mean_impact_energy_J = 0;
  double ledger_residual_rel = 0;
  // Relative differences from the reference (this - ref) / ref, and the combined 1-sigma
  // statistical uncertainty of the E_d difference, sqrt(s_ref^2 + s^2) / E_d_ref.
  double err_E_d = 0, err_head_on = 0, err_collision_rate = 0, err_mean_impact_energy = 0, sigma_E_d = 0;
  bool significant() const { return std::fabs(err_E_d) > 2 * sigma_E_d; }  ///< beyond 2 sigma
};

/// The row's figures from a run's summary.
TradeoffRow row_from_summary(const NumericalSetting& s, const RunSummary& summary);
/// Fill the err_* and sigma fields of `row` against `ref`.
void compare_with_reference(TradeoffRow& row, const TradeoffRow& ref);
/// The cheapest (by wall time) successful row other than the reference `ref`, of `engine` if
/// given, whose |err_E_d| <= tolerance, if any.
std::optional<TradeoffRow> cheapest_within(const std::vector<TradeoffRow>& rows, const NumericalSetting& ref,
                                           double tolerance, std::optional<EngineKind> engine = std::nullopt);

struct TradeoffCommand {
  std::string scene, output, reference = "soft:n=200";
  std::vector<std::string> settings;   ///< empty: default_ladder()
  std::vector<std::string> sets;       ///< scene overrides applied to every run
  std::optional<double> duration, warmup;
  double budget_s = 1800;              ///< wall-time limit per setting [s]; a run beyond it is reported as failed
  bool quiet = false, no_plots = false;
};

/// Runs the reference and every setting one after the other (wall times are not disturbed by
/// a sibling run), writes DIR/tradeoff.csv, DIR/tradeoff.md and the Pareto figure. Returns the
/// process exit code.
int run_tradeoff(const TradeoffCommand& args);

}  // namespace millsim::compare

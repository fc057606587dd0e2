#include "compare/report.hpp"

#include <gsl/gsl_cdf.h>
#include "engines/make_engine.hpp"

#include "io/run_file.hpp"
#include "io/table_file.hpp"
#include "millsim/commit.hpp"
#include "millsim/version.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

namespace millsim::compare {

namespace {

std::string f(const char* format, double x) {
  char b[64];
  std::snprintf(b, sizeof b, format, x);
  return b;
}

bool same_group(const Cell& a, const Cell& b) {
  return a.reading == b.reading && a.engine == b.engine && a.diameter_mm == b.diameter_mm &&
         a.ball_mass_g == b.ball_mass_g && a.powder_mass_g == b.powder_mass_g;
}

std::vector<std::string> readings_of(const std::vector<Point>& pts) {
  std::vector<std::string> r;
  for (const Point& p : pts)
    if (std::find(r.begin(), r.end(), p.reading) == r.end()) r.push_back(p.reading);
  return r;
}
/// The engines with points in reading `rd`, in the study's order of engine kinds.
std::vector<EngineKind> engines_in(const std::vector<Point>& pts, const std::string& rd) {
  std::vector<EngineKind> r;
  for (EngineKind e : {EngineKind::soft, EngineKind::event})
    if (std::any_of(pts.begin(), pts.end(), [&](const Point& p) { return p.reading == rd && p.engine == e; })) r.push_back(e);
  return r;
}
/// Whether the paper's findings are tested on reading `rd` (Reading::findings).
bool tests_findings(const Study& study, const std::string& rd) {
  for (const Reading& r : study.readings)
    if (r.name == rd) return r.findings;
  return true;
}
std::vector<double> sizes_of(const std::vector<Point>& pts) {
  std::set<double> s;
  for (const Point& p : pts) s.insert(p.diameter_mm);
  return {s.begin(), s.end()};
}

const Point* find_point(const std::vector<Point>& pts, const std::string& reading, EngineKind e, double d, double mb,
                        double mp) {
  for (const Point& p : pts)
    if (p.reading == reading && p.engine == e && p.diameter_mm == d && p.ball_mass_g == mb && p.powder_mass_g == mp)
      return &p;
  return nullptr;
}

}  // namespace

std::vector<Point> average_over_seeds(const std::vector<Cell>& cells, const std::vector<CellResult>& results) {
  std::vector<Point> pts;
  std::vector<bool> used(cells.size(), false);
  for (std::size_t a = 0; a < cells.size(); ++a) {
    if (used[a]) continue;
    std::vector<const RunSummary*> group;
    for (std::size_t b = a; b < cells.size(); ++b)
      if (!used[b] && same_group(cells[a], cells[b])) group.push_back(&results[b].summary), used[b] = true;
    const Cell& c = cells[a];
    Point p{c.reading, c.engine, c.diameter_mm, c.ball_mass_g, c.powder_mass_g, c.restitution};
    p.n_seeds = static_cast<int>(group.size());
    const double n = static_cast<double>(group.size());
    // The mean over seeds of a value and its error: from the replicas with two seeds or more,
    // else from the cells' own block errors.
    auto mean_err = [&](double& mean, double& err, auto value, auto error) {
      std::vector<double> v;
      double block_var = 0;
      for (const RunSummary* s : group) v.push_back(value(*s)), block_var += std::pow(error(*s), 2) / (n * n);
      mean = std::accumulate(v.begin(), v.end(), 0.0) / n;
      double var = 0;
      for (double x : v) var += (x - mean) * (x - mean);
      err = v.size() >= 2 ? std::sqrt(var / (n - 1) / n) : std::sqrt(block_var);
    };
    mean_err(p.E_d, p.E_d_err, [](const RunSummary& s) { return s.E_d_W; }, [](const RunSummary& s) { return s.E_d_stderr_W; });
    mean_err(p.collision_rate, p.collision_rate_err, [](const RunSummary& s) { return s.collision_rate_per_s; },
             [](const RunSummary& s) { return s.collision_rate_stderr_per_s; });
    mean_err(p.mean_impact_energy, p.mean_impact_energy_err, [](const RunSummary& s) { return s.mean_impact_energy_J; },
             [](const RunSummary& s) { return s.mean_impact_energy_stderr_J; });
    mean_err(p.head_on_share, p.head_on_share_err, [](const RunSummary& s) { return s.head_on_dissipation_share; },
             [](const RunSummary& s) { return s.head_on_dissipation_share_stderr; });
    for (const RunSummary* s : group) {
      p.n_balls += static_cast<double>(s->n_balls) / n;
      p.m_b_g += s->total_ball_mass_g / n;
      const double onsets = static_cast<double>(s->impacts + s->impacts_below_real_speed);
      p.onset_rate += (s->measured_s > 0 ? onsets / s->measured_s : NAN) / n;
      p.share_80_90 += (s->impacts > 0 ? static_cast<double>(s->impacts_grazing_80_90) / static_cast<double>(s->impacts) : NAN) / n;
      p.head_on += s->E_d_head_on_W / n;
      p.glancing += s->E_d_glancing_W / n;
      p.ball_ball += s->E_d_ball_ball_W / n;
      p.ball_wall += s->E_d_ball_wall_W / n;
      p.long_contacts += s->E_d_long_contacts_W / n;
      p.frac_above_1e5 += s->impacts_fraction_above_1e5_J / n;
      p.frac_above_1e2 += s->impacts_fraction_above_1e2_J / n;
    }
    p.onset_rate_err = p.collision_rate > 0 ? p.collision_rate_err * p.onset_rate / p.collision_rate : NAN;
    pts.push_back(p);
  }
  return pts;
}

LogLogFit slope_of(const std::vector<Point>& pts, const std::string& reading, EngineKind engine, double d) {
  std::vector<double> x, y, err;
  for (const Point& p : pts)
    if (p.reading == reading && p.engine == engine && (d <= 0 || p.diameter_mm == d) && p.E_d > 0 && p.m_b_g > 0)
      x.push_back(p.m_b_g), y.push_back(p.E_d), err.push_back(p.E_d_err);
  if (x.size() < 2) return LogLogFit{NAN, NAN, NAN, NAN, static_cast<int>(x.size()), NAN, false};
  return fit_log_log(x, y, err);
}

LogLogFit rate_slope(const std::vector<Point>& pts, const std::string& reading, EngineKind engine, double d, bool onsets) {
  std::vector<double> x, y, err;
  for (const Point& p : pts) {
    const double f = onsets ? p.onset_rate : p.collision_rate;
    if (p.reading == reading && p.engine == engine && p.diameter_mm == d && f > 0 && p.n_balls > 0)
      x.push_back(p.n_balls), y.push_back(f), err.push_back(onsets ? p.onset_rate_err : p.collision_rate_err);
  }
  // The same ball count twice (two loads rounding to one count) is two points; three distinct
  // counts are needed for an interval.
  if (std::set<double>(x.begin(), x.end()).size() < 3) return LogLogFit{NAN, NAN, NAN, NAN, static_cast<int>(x.size()), NAN, false};
  return fit_log_log(x, y, err);
}

namespace {

namespace fs = std::filesystem;

/// cells.csv: one row per cell, in the study's order.
void write_cells_csv(const std::string& dir, const std::vector<Cell>& cells, const std::vector<CellResult>& results) {
  std::ofstream csv(fs::path(dir) / "cells.csv");
  const char* cols[] = {"n_balls", "E_d_W", "E_d_stderr_W", "E_d_head_on_W", "E_d_glancing_W", "E_d_ball_ball_W",
                        "E_d_ball_wall_W", "E_d_long_contacts_W", "collision_rate_per_s", "collision_rate_stderr_per_s",
                        "impacts", "impacts_grazing_80_90", "impacts_below_real_speed", "impacts_flagged_tc_elastic", "impacts_flagged_reload", "E_d_flagged_tc_elastic_W",
                        "E_d_flagged_reload_W", "mean_impact_energy_J", "mean_impact_energy_stderr_J",
                        "head_on_dissipation_share", "head_on_dissipation_share_stderr", "impacts_fraction_above_1e-5_J",
                        "impacts_fraction_above_1e-2_J", "mb_over_E_d_kg_per_W", "mb_over_E_d_head_on_kg_per_W",
                        "mb_over_E_d_glancing_kg_per_W", "ledger_residual_rel"};  // no wall time: the table is the same wherever a cell ran
  // ball_mass_g is the balls placed (what the fits use), nominal_ball_mass_g the study's load
  // (C_R m_p, what names the cell); charge_ratio is the study's, nominal.
  csv << "reading,engine,diameter_mm,nominal_ball_mass_g,ball_mass_g,powder_mass_g,charge_ratio,restitution,seed";
  for (const char* c : cols) csv << "," << c;
  csv << ",key\n";
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const Cell& c = cells[k];
    csv << c.reading << "," << engine_name(c.engine) << "," << c.diameter_mm << "," << c.ball_mass_g << ","
        << f("%.10g", results[k].summary.total_ball_mass_g) << "," << c.powder_mass_g
        << "," << (c.powder_mass_g > 0 ? c.ball_mass_g / c.powder_mass_g : NAN) << "," << c.restitution << "," << c.seed;
    for (const char* col : cols) csv << "," << f("%.10g", results[k].summary.number(col));
    csv << "," << c.key << "\n";
  }
}

/// study.h5: the table and the spectra, for the figures.
void write_study_h5(const Study& study, const std::vector<Cell>& cells, const std::vector<CellResult>& results,
                    const std::string& dir, const std::string& report) {
  H5Table t;
  std::vector<std::string> reading, engine, key;
  std::vector<double> d, mb, nominal, mp, e, seed;
  std::vector<std::vector<double>> ef, af;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    reading.push_back(cells[k].reading);
    engine.push_back(engine_name(cells[k].engine));
    key.push_back(cells[k].key);
    d.push_back(cells[k].diameter_mm);
    mb.push_back(results[k].summary.total_ball_mass_g);
    nominal.push_back(cells[k].ball_mass_g);
    mp.push_back(cells[k].powder_mass_g);
    e.push_back(cells[k].restitution);
    seed.push_back(static_cast<double>(cells[k].seed));
    ef.push_back(results[k].energy_fraction);
    af.push_back(results[k].angle_dissipation_fraction);
  }
  t.text = {{"reading", reading}, {"engine", engine}, {"key", key}};
  t.numbers = {{"diameter_mm", d}, {"ball_mass_g", mb}, {"nominal_ball_mass_g", nominal}, {"powder_mass_g", mp}, {"restitution", e}, {"seed", seed}};
  for (const char* col : {"n_balls", "E_d_W", "E_d_stderr_W", "E_d_head_on_W", "E_d_glancing_W", "E_d_ball_ball_W",
                          "E_d_ball_wall_W", "collision_rate_per_s", "mb_over_E_d_kg_per_W", "mb_over_E_d_head_on_kg_per_W",
                          "mb_over_E_d_glancing_kg_per_W", "collision_rate_stderr_per_s", "mean_impact_energy_J",
                          "head_on_dissipation_share", "head_on_dissipation_share_stderr", "impacts", "impacts_grazing_80_90",
                          "impacts_below_real_speed", "measured_s", "wall_time_s"}) {
    std::vector<double> v;
    for (const auto& r : results) v.push_back(r.summary.number(col));
    t.numbers.emplace_back(col, v);
  }
  t.numbers.emplace_back("energy_edges_J", results.empty() ? std::vector<double>{} : results[0].energy_edges_J);
  t.numbers.emplace_back("angle_edges_deg", results.empty() ? std::vector<double>{} : results[0].angle_edges_deg);
  t.rows = {{"energy_fraction", ef}, {"angle_dissipation_fraction", af}};
  write_table_file((fs::path(dir) / "study.h5").string(), "cells", t,
                   {{"millsim_version", kVersion},
                    {"millsim_commit", kCommit},
                    {"compiler", kCompiler},
                    {"created_utc", utc_timestamp()},
                    {"study", study.name},
                    {"study_file", study.source},
                    {"cells", std::to_string(cells.size())},
                    {"readings", std::to_string(study.readings.size())},
                    {"report_md", report}});
}

/// "E_d ∝ m_b?" per reading and engine, pooled and per size, on the balls placed.
std::string proportionality_section(const Study& study, const std::vector<Point>& pts) {
  std::ostringstream md;
  md << "## Is E_d proportional to the total ball mass m_b?\n\n"
     << "m_b is the mass of the balls placed (number x ball mass), not the nominal load: at 9.52 mm the nominal 5 g "
        "holds one ball of 3.55 g. Log-log slope p of E_d against m_b, each point weighted by its error, with its 95 % "
        "interval (the unweighted slope beside it). A verdict **holds** when the interval lies inside 1 ± "
     << study.tolerance << ", *fails* when it lies outside, and *cannot tell* when it reaches both; it is not "
        "testable with fewer than 3 loads. k is the fit E_d = k m_b through the origin.\n\n";
  md << "| reading | engine | sizes | p | 95 % interval | p unweighted | k (W/g) | R² | verdict |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& rd : readings_of(pts))
    for (EngineKind e : engines_in(pts, rd)) {
      auto row = [&](double d) {
        const LogLogFit lf = slope_of(pts, rd, e, d);
        std::vector<double> x, y;
        for (const Point& p : pts)
          if (p.reading == rd && p.engine == e && (d <= 0 || p.diameter_mm == d)) x.push_back(p.m_b_g), y.push_back(p.E_d);
        const OriginFit of = x.empty() ? OriginFit{} : fit_through_origin(x, y);
        const Verdict v = proportionality_verdict(lf, study.tolerance);
        md << "| " << rd << " | " << engine_name(e) << " | " << (d <= 0 ? std::string("all") : f("%g mm", d)) << " | "
           << f("%.3f", lf.p) << " | [" << f("%.3f", lf.p_lo) << ", " << f("%.3f", lf.p_hi) << "] | " << f("%.3f", lf.p_unweighted)
           << " | " << f("%.4g", of.k) << " | " << f("%.4f", of.r2) << " | **" << v.word() << "** |\n";
      };
      row(0);
      for (double d : sizes_of(pts)) row(d);
    }
  md << "\n";
  for (const std::string& rd : readings_of(pts))
    for (EngineKind e : engines_in(pts, rd))
      md << "- " << rd << ", " << engine_name(e) << " engine, all sizes: " << proportionality_verdict(slope_of(pts, rd, e), study.tolerance).text
         << "\n";
  return md.str();
}

/// One quantity of two engines side by side: "a ± σa | b ± σb | b/a ± σ" (or b - a for a
/// share), and whether they differ by more than 2 sigma.
struct Compared {
  std::string text;
  bool differs = false;
};
Compared compare_values(double a, double sa, double b, double sb, bool as_difference, const char* fmt) {
  Compared c;
  const double va = std::isfinite(sa) ? sa : 0.0, vb = std::isfinite(sb) ? sb : 0.0;
  double x, sx;
  if (as_difference) {
    x = b - a, sx = std::hypot(va, vb);
    c.differs = std::fabs(x) > 2 * sx;
  } else {
    x = a != 0 ? b / a : NAN;
    sx = std::fabs(x) * std::hypot(a != 0 ? va / a : 0.0, b != 0 ? vb / b : 0.0);
    c.differs = !(std::fabs(x - 1) <= 2 * sx);
  }
  c.text = f(fmt, a) + " ± " + f("%.2g", sa) + " | " + f(fmt, b) + " ± " + f("%.2g", sb) + " | " +
           (as_difference ? f("%+.3f", x) : f("%.3f", x)) + " ± " + f("%.3f", sx) + (c.differs ? " **≠**" : "");
  return c;
}

/// The engines side by side on E_d, the collision frequency, the mean energy per impact and
/// the head-on share, each with its uncertainty.
std::string cross_engine_section(const std::vector<Point>& pts) {
  std::ostringstream md;
  md << "\n## How far do the engines agree?\n\n"
     << "Per cell, soft and event side by side with 1-sigma uncertainties: E_d, the collision frequency f and the mean "
        "energy per impact (real impacts only: approaching at the real-impact speed, 1 % of the wall's peak speed, or faster) as event/soft ratios, the head-on "
        "share of E_d as the difference event - soft. **≠** marks a value more than 2 sigma from agreement; a cell agrees "
        "when none is marked. Where E_d differs, the impact class whose dissipation differs most is named.\n\n";
  md << "| reading | d (mm) | m_b (g) | m_p (g) | E_d soft (W) | E_d event (W) | ratio | f soft (1/s) | f event (1/s) | ratio | "
        "E/impact soft (J) | E/impact event (J) | ratio | head-on share soft | event | difference | verdict | largest E_d difference |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& rd : readings_of(pts)) {
    double lo = 1e300, hi = -1e300;
    int cells = 0, agree = 0;
    for (const Point& s : pts) {
      if (s.reading != rd || s.engine != EngineKind::soft) continue;
      const Point* ev = find_point(pts, rd, EngineKind::event, s.diameter_mm, s.ball_mass_g, s.powder_mass_g);
      if (!ev || s.E_d <= 0) continue;
      const Compared ed = compare_values(s.E_d, s.E_d_err, ev->E_d, ev->E_d_err, false, "%.4g");
      const Compared fr = compare_values(s.collision_rate, s.collision_rate_err, ev->collision_rate, ev->collision_rate_err, false, "%.4g");
      const Compared me = compare_values(s.mean_impact_energy, s.mean_impact_energy_err, ev->mean_impact_energy,
                                         ev->mean_impact_energy_err, false, "%.3g");
      const Compared ho = compare_values(s.head_on_share, s.head_on_share_err, ev->head_on_share, ev->head_on_share_err, true, "%.3f");
      const double ratio = ev->E_d / s.E_d;
      lo = std::min(lo, ratio), hi = std::max(hi, ratio);
      std::string verdict, sep;
      for (const auto& [name, c] : {std::pair<const char*, const Compared*>{"E_d", &ed}, {"f", &fr}, {"E/impact", &me}, {"head-on share", &ho}})
        if (c->differs) verdict += sep + name, sep = ", ";
      ++cells, agree += verdict.empty();
      std::string where = "-";
      if (ed.differs) {
        const std::tuple<const char*, double, double> parts[] = {{"ball-ball", s.ball_ball, ev->ball_ball},
                                                                 {"ball-wall", s.ball_wall, ev->ball_wall},
                                                                 {"head-on (<30°)", s.head_on, ev->head_on},
                                                                 {"glancing", s.glancing, ev->glancing},
                                                                 {"soft contacts > 2 t_c", s.long_contacts, ev->long_contacts}};
        double best = -1;
        for (const auto& [name, a, b] : parts)
          if (std::fabs(b - a) > best) best = std::fabs(b - a), where = std::string(name) + " " + f("%+.3g W", b - a);
      }
      md << "| " << rd << " | " << s.diameter_mm << " | " << s.ball_mass_g << " | " << s.powder_mass_g << " | " << ed.text << " | "
         << fr.text << " | " << me.text << " | " << ho.text << " | " << (verdict.empty() ? "agrees" : "differs: " + verdict) << " | "
         << where << " |\n";
    }
    if (lo <= hi)
      md << "\n" << rd << ": " << agree << " of " << cells << " cells agree on all four; E_d(event)/E_d(soft) ranges from "
         << f("%.3f", lo) << " to " << f("%.3f", hi) << ".\n\n";
  }
  return md.str();
}

/// A finding's verdict from its parts' outcomes, with the parts' reasons joined.
Verdict verdict_of(const std::vector<std::pair<Outcome, std::string>>& parts) {
  Verdict v;
  std::vector<Outcome> o;
  for (const auto& [out, why] : parts) {
    o.push_back(out);
    if (!why.empty()) v.reason += (v.reason.empty() ? "" : "; ") + why;
  }
  v.outcome = combined(o);
  return v;
}

/// The values of one size's points.
template <class F>
std::vector<double> values_at(const std::vector<Point>& pts, const std::string& rd, EngineKind e, double d, F value) {
  std::vector<double> v;
  for (const Point& p : pts)
    if (p.reading == rd && p.engine == e && p.diameter_mm == d) v.push_back(value(p));
  return v;
}

/// d is the paper's size `paper_mm` (to 0.01 mm).
bool is_size(double d, double paper_mm) { return std::fabs(d - paper_mm) < 0.01; }
bool has_size(const std::vector<double>& sizes, double d) {
  return std::any_of(sizes.begin(), sizes.end(), [&](double s) { return is_size(s, d); });
}

}  // namespace

Findings findings_of(const Study& study, const std::vector<Point>& pts, const std::string& rd, EngineKind e) {
  Findings F;
  const auto sizes = sizes_of(pts);
  const double tol = study.tolerance;
  // 9.1: E_d ∝ m_b pooled and at every size, with one E_d/m_b across sizes (within 1.3x).
  {
    std::vector<std::pair<Outcome, std::string>> parts;
    const LogLogFit all_sizes = slope_of(pts, rd, e);
    const Verdict pooled = proportionality_verdict(all_sizes, tol);
    parts.emplace_back(pooled.outcome, "pooled slope " + f("%.3f", all_sizes.p) + " " + pooled.word());
    std::string per_size, size_words;
    double kmin = INFINITY, kmax = -INFINITY, smin = 0, smax = 0;
    for (double d : sizes) {
      const LogLogFit lf = slope_of(pts, rd, e, d);
      const Verdict v = proportionality_verdict(lf, tol);
      parts.emplace_back(v.outcome, "");
      size_words += (size_words.empty() ? "" : ", ") + std::string(v.word());
      per_size += (per_size.empty() ? "" : ", ") + f("%g mm ", d) + f("p = %.3f ", lf.p) + "[" + f("%.3f", lf.p_lo) + ", " +
                  f("%.3f", lf.p_hi) + "] " + v.word();
      std::vector<double> x = values_at(pts, rd, e, d, [](const Point& p) { return p.m_b_g; });
      std::vector<double> y = values_at(pts, rd, e, d, [](const Point& p) { return p.E_d; });
      if (x.empty()) continue;
      const OriginFit of = fit_through_origin(x, y);
      if (of.k < kmin) kmin = of.k, smin = of.k_stderr;
      if (of.k > kmax) kmax = of.k, smax = of.k_stderr;
    }
    Outcome spread = Outcome::not_testable;
    std::string spread_text = "one ball size";
    if (sizes.size() >= 2 && kmin > 0) {
      // The largest E_d/m_b over the smallest, its 95 % interval from the two relative errors in
      // quadrature (on the log of the ratio).
      const double r = kmax / kmin, sl = std::hypot(smax / kmax, smin / kmin);
      const double lo = r * std::exp(-1.96 * sl), hi = r * std::exp(1.96 * sl);
      spread = interval_outcome(std::max(lo, 1.0), std::max(hi, 1.0), 1.0, 1.3);
      spread_text = "E_d/m_b from " + f("%.3g", kmin) + " to " + f("%.3g", kmax) + " W/g across " + std::to_string(sizes.size()) +
                    " sizes, ratio " + f("%.2f", r) + " (" + interval_reason(spread, std::max(lo, 1.0), std::max(hi, 1.0), 1.0, 1.3, "interval") + ")";
    }
    parts.emplace_back(spread, "per size " + size_words + "; size spread " + std::string(outcome_word(spread)));
    F.v91 = verdict_of(parts);
    F.v91.text = "9.1 E_d ∝ m_b at every size, nearly independent of ball size: **" + std::string(F.v91.word()) + "** (" +
                 pooled.text + "; per size: " + per_size + "; " + spread_text + ")";
  }
  // 9.2: collision frequency ∝ number of balls at each size (Fig. 4), real impacts; every
  // contact onset beside it.
  {
    std::vector<std::pair<Outcome, std::string>> parts;
    std::string rows;
    for (double d : sizes) {
      const LogLogFit real = rate_slope(pts, rd, e, d, false), all = rate_slope(pts, rd, e, d, true);
      if (!std::isfinite(real.p_lo)) {
        rows += (rows.empty() ? "" : "; ") + f("%g mm: not testable (fewer than 3 ball counts)", d);
        continue;
      }
      const Outcome o = interval_outcome(real.p_lo, real.p_hi, 1 - tol, 1 + tol);
      parts.emplace_back(o, f("%g mm ", d) + outcome_word(o));
      rows += (rows.empty() ? "" : "; ") + f("%g mm: real impacts ", d) + f("f ∝ N^%.3f ", real.p) + "[" + f("%.3f", real.p_lo) + ", " +
              f("%.3f", real.p_hi) + "] **" + outcome_word(o) + "**, every contact onset " +
              (std::isfinite(all.p_lo) ? f("N^%.3f ", all.p) + "[" + f("%.3f", all.p_lo) + ", " + f("%.3f", all.p_hi) + "]"
                                       : std::string("-"));
    }
    F.v92 = verdict_of(parts);
    if (parts.empty()) F.v92.reason = "fewer than 3 ball counts at every size";
    F.v92.text = "9.2 collision frequency ∝ number of balls at each size (real impacts; the band 1 ± " + f("%g", tol) + "): **" +
                 F.v92.word() + "** (" + rows + ")";
  }
  // 9.3 and 9.4 are the paper's Figs. 3 and 2, drawn for C_R 5 and m_p 2 g at each size: tested
  // on that cell (else the load nearest its 10 g of balls), with the cell's own errors.
  std::vector<const Point*> fig;  // one per size, in the order of `sizes`
  for (double d : sizes) {
    const Point* best = nullptr;
    for (const Point& p : pts) {
      if (p.reading != rd || p.engine != e || p.diameter_mm != d) continue;
      auto miss = [](const Point& q) { return std::fabs(q.ball_mass_g - 10.0) + (std::fabs(q.powder_mass_g - 2.0) > 1e-9 ? 1e-3 : 0.0); };
      if (!best || miss(p) < miss(*best)) best = &p;
    }
    fig.push_back(best);
  }
  std::string fig_cell = "the C_R 5, m_p 2 g cell of each size (10 g of balls)";
  for (const Point* p : fig)
    if (p && (std::fabs(p->ball_mass_g - 10.0) > 1e-9 || std::fabs(p->powder_mass_g - 2.0) > 1e-9))
      fig_cell = "at each size the load nearest the paper's C_R 5, m_p 2 g (10 g of balls)";
  // A fraction f of the real impacts, with the binomial error inflated by the impact count's
  // own overdispersion (its block error over the Poisson one): r sqrt(f (1 - f)), r the
  // collision rate's relative error.
  auto fraction_interval = [](const Point& p, double f) {
    const double r = p.collision_rate > 0 ? p.collision_rate_err / p.collision_rate : NAN;
    const double half = 1.96 * r * std::sqrt(std::max(f * (1 - f), 0.0));
    return std::pair<double, double>{f - half, f + half};
  };
  // 9.3: head-on share of E_d grows with size, towards ~10 % at the largest; most real impacts
  // at 80-90 deg.
  {
    std::vector<std::pair<Outcome, std::string>> parts;
    std::string rows;
    std::vector<Outcome> majority;
    for (std::size_t k = 0; k < sizes.size(); ++k) {
      if (!fig[k]) continue;
      const Point& p = *fig[k];
      const auto [lo, hi] = fraction_interval(p, p.share_80_90);
      const Outcome o = interval_outcome(lo, hi, 0.5, 1.0);
      majority.push_back(o);
      rows += (rows.empty() ? "" : "; ") + f("%g mm: head-on share of E_d ", sizes[k]) + f("%.1f", 100 * p.head_on_share) + " ± " +
              f("%.1f %%", 100 * p.head_on_share_err) + ", real impacts at 80–90° " + f("%.1f %%", 100 * p.share_80_90) + " [" +
              f("%.1f", 100 * lo) + ", " + f("%.1f", 100 * hi) + "] (a majority: " + outcome_word(o) + ")";
    }
    Outcome grows = Outcome::not_testable, largest = Outcome::not_testable;
    std::string grow_text = "one ball size";
    if (sizes.size() >= 2 && fig.front() && fig.back()) {
      const Point &small = *fig.front(), &big = *fig.back();
      const double diff = big.head_on_share - small.head_on_share;
      const double half = 1.96 * std::hypot(big.head_on_share_err, small.head_on_share_err);
      grows = interval_outcome(diff - half, diff + half, 0.0, INFINITY);
      const double blo = big.head_on_share - 1.96 * big.head_on_share_err, bhi = big.head_on_share + 1.96 * big.head_on_share_err;
      largest = interval_outcome(blo, bhi, 0.05, 0.2);
      grow_text = "largest less smallest size " + f("%+.1f", 100 * diff) + " points (" +
                  interval_reason(grows, 100 * (diff - half), 100 * (diff + half), 0, INFINITY, "interval") + "); at the largest size [" +
                  f("%.1f", 100 * blo) + ", " + f("%.1f", 100 * bhi) + "] % against 5–20 %: " + outcome_word(largest);
    }
    parts.emplace_back(grows, std::string("growth with size ") + outcome_word(grows));
    parts.emplace_back(largest, std::string("~10 % at the largest ") + outcome_word(largest));
    const Outcome most = combined(majority);
    parts.emplace_back(most, std::string("80–90° majority at every size ") + outcome_word(most));
    F.v93 = verdict_of(parts);
    F.v93.text = "9.3 head-on share of E_d grows with ball size towards ~10 %, most real impacts at 80–90° (" + fig_cell + "): **" +
                 std::string(F.v93.word()) + "** (" + rows + "; " + grow_text + ")";
  }
  // 9.4: energy per impact: most below 1e-5 J at 2.36 mm, most below 1e-2 J at 3.16 and 4.76
  // mm, some (>= 0.01 %) above 1e-2 J at 9.52 mm.
  {
    std::vector<std::pair<Outcome, std::string>> parts;
    std::string rows;
    for (std::size_t k = 0; k < sizes.size(); ++k) {
      if (!fig[k]) continue;
      const Point& p = *fig[k];
      const double d = sizes[k];
      Outcome o = Outcome::not_testable;
      const char* what = "";
      if (is_size(d, 2.36)) {
        const auto [lo, hi] = fraction_interval(p, p.frac_above_1e5);
        o = interval_outcome(lo, hi, 0.0, 0.5), what = "most below 1e-5 J";
      } else if (is_size(d, 3.16) || is_size(d, 4.76)) {
        const auto [lo, hi] = fraction_interval(p, p.frac_above_1e2);
        o = interval_outcome(lo, hi, 0.0, 0.5), what = "most below 1e-2 J";
      } else if (is_size(d, 9.52)) {
        const auto [lo, hi] = fraction_interval(p, p.frac_above_1e2);
        o = interval_outcome(lo, hi, 1e-4, 1.0), what = "some above 1e-2 J";
      }
      if (o != Outcome::not_testable) parts.emplace_back(o, f("%g mm ", d) + outcome_word(o));
      rows += (rows.empty() ? "" : "; ") + f("%g mm: ", d) + f("%.1f %% above 1e-5 J, ", 100 * p.frac_above_1e5) +
              f("%.2f %% above 1e-2 J", 100 * p.frac_above_1e2) +
              (o == Outcome::not_testable ? std::string("") : std::string(" (") + what + ": " + outcome_word(o) + ")");
    }
    F.v94 = verdict_of(parts);
    if (!(has_size(sizes, 2.36) && has_size(sizes, 9.52))) {
      F.v94.outcome = Outcome::not_testable;
      F.v94.reason = std::string("the study has no ") + (has_size(sizes, 2.36) ? "" : "2.36 mm ") +
                     (!has_size(sizes, 2.36) && !has_size(sizes, 9.52) ? "or " : "") + (has_size(sizes, 9.52) ? "" : "9.52 mm ") + "balls";
    }
    F.v94.text = "9.4 energy per impact mostly < 1e-5 J at 2.36 mm, mostly < 1e-2 J at 3.16 and 4.76 mm, some (≥ 0.01 %) > 1e-2 J at "
                 "9.52 mm (" + fig_cell + "): **" + std::string(F.v94.word()) + "** (" + rows + ")";
  }
  for (Verdict* v : {&F.v91, &F.v92, &F.v93, &F.v94}) {
    const std::string bold = "**" + std::string(v->word()) + "**";
    const auto at = v->text.find(bold);
    if (at != std::string::npos) v->text.replace(at, bold.size(), "**" + std::string(v->word()) + "** (" + v->reason + ")");
  }
  return F;
}

std::vector<std::string> verdict_lines(const Study& study, const std::vector<Point>& pts) {
  std::vector<std::string> lines;
  for (const std::string& rd : readings_of(pts))
    for (EngineKind e : engines_in(pts, rd)) {
      if (!tests_findings(study, rd)) continue;
      const Findings F = findings_of(study, pts, rd, e);
      std::string l = rd + ", " + engine_name(e) + ":";
      const char* names[] = {"9.1 E_d ∝ m_b", "9.2 f ∝ N", "9.3 head-on share", "9.4 energy per impact"};
      const Verdict* vs[] = {&F.v91, &F.v92, &F.v93, &F.v94};
      for (int k = 0; k < 4; ++k) l += std::string(k ? ";" : "") + " " + names[k] + " " + vs[k]->word() + " (" + vs[k]->reason + ")";
      lines.push_back(l);
    }
  return lines;
}

namespace {
}  // namespace

/// What the study cost: its wall time, and the cells' wall time per reading and engine.
/// The study's E_d in the words of mechanochemistry (docs/impact_statistics.md, "In the users'
/// words"): per reading and engine, the range over the cells of the specific power (E_d per kg
/// of the balls placed and per g of powder), of the energy dose per hour of milling, and of the
/// stress frequency (the real-impact rate f).
std::string users_words_section(const std::vector<Point>& pts) {
  std::ostringstream md;
  md << "\n## In the users' words\n\n"
     << "The same E_d as specific power (per kg of the balls placed, and per g of powder) and as the energy dose one "
        "hour of milling gives (J per g of powder); the collision frequency f of real impacts is the stress "
        "frequency, and each cell's impact-energy spectrum (`/spectra/energy` of its run file) its stress-energy "
        "distribution. Ranges over the reading's cells.\n\n"
     << "| reading | engine | specific power (W/kg balls) | specific power (W/g powder) | dose (J/g per h) | stress frequency (1/s) |\n"
     << "|---|---|---|---|---|---|\n";
  auto range = [](double lo, double hi) { return lo > hi ? std::string("—") : f("%.4g", lo) + " – " + f("%.4g", hi); };
  for (const std::string& rd : readings_of(pts))
    for (EngineKind e : engines_in(pts, rd)) {
      double p_lo = 1e300, p_hi = -1e300, g_lo = 1e300, g_hi = -1e300, f_lo = 1e300, f_hi = -1e300;
      for (const Point& p : pts) {
        if (p.reading != rd || p.engine != e || !(p.m_b_g > 0)) continue;
        const double per_kg = p.E_d / (1e-3 * p.m_b_g);
        p_lo = std::min(p_lo, per_kg), p_hi = std::max(p_hi, per_kg);
        if (p.powder_mass_g > 0) {
          const double per_g = p.E_d / p.powder_mass_g;
          g_lo = std::min(g_lo, per_g), g_hi = std::max(g_hi, per_g);
        }
        f_lo = std::min(f_lo, p.collision_rate), f_hi = std::max(f_hi, p.collision_rate);
      }
      md << "| " << rd << " | " << engine_name(e) << " | " << range(p_lo, p_hi) << " | " << range(g_lo, g_hi) << " | "
         << (g_lo > g_hi ? std::string("—") : range(3600 * g_lo, 3600 * g_hi)) << " | " << range(f_lo, f_hi) << " |\n";
    }
  return md.str();
}

std::string cost_section(const std::vector<Cell>& cells, const std::vector<CellResult>& results, double study_wall_s) {
  std::map<std::pair<std::string, std::string>, std::pair<int, double>> by;  // (reading, engine) -> cells, core-s
  double total = 0;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    auto& [n, s] = by[{cells[k].reading, engine_name(cells[k].engine)}];
    ++n;
    s += results[k].summary.wall_time_s;
    total += results[k].summary.wall_time_s;
  }
  std::ostringstream o;
  o << "\n## Cost\n\n";
  if (std::isfinite(study_wall_s))
    o << "The cells took " << f("%.1f", study_wall_s) << " s of wall time in this command (" << f("%.0f", total)
      << " core-seconds of runs).\n\n";
  else
    o << "The cells were reused or merged from earlier runs: " << f("%.0f", total) << " core-seconds of runs in all.\n\n";
  o << "| reading | engine | cells | core-seconds | share |\n|---|---|---|---|---|\n";
  for (const auto& [key, v] : by)
    o << "| " << key.first << " | " << key.second << " | " << v.first << " | " << f("%.1f", v.second) << " | "
      << f("%.1f", total > 0 ? 100 * v.second / total : 0.0) << " % |\n";
  return o.str();
}

std::string write_report(const Study& study, const std::vector<Cell>& cells, const std::vector<CellResult>& results,
                         const std::string& dir, double study_wall_s) {
  fs::create_directories(dir);
  write_cells_csv(dir, cells, results);
  const std::vector<Point> pts = average_over_seeds(cells, results);
  std::ostringstream md;
  md << "# millsim study: " << study.name << "\n\n";
  md << "millsim " << kVersion << "; " << cells.size() << " cells: " << study.diameters_mm.size() << " sizes x "
     << study.loads.size() << " loads x " << study.seeds.size() << " seed(s) in each reading:\n\n";
  for (const Reading& r : study.readings) {
    std::string engines;
    for (EngineKind e : r.engines) engines += (engines.empty() ? "" : " and ") + std::string(engine_name(e));
    md << "- **" << r.name << "**: " << engines << " engine" << (r.engines.size() > 1 ? "s" : "") << ", " << r.duration_s
       << " s simulated per cell, window from " << r.warmup_s << " s, restitution "
       << (r.restitution_model == RestitutionModel::fixed
               ? "fixed e = " + f("%.2f", study.restitution)
               : "by the coverage model on [" + f("%.2f", study.e_min) + ", " + f("%.2f", study.e_max) + "] (C_R / d mapped linearly)")
       << (r.findings ? "" : "; it compares the engines on the same cells, the paper's findings are not tested on it") << ".\n";
  }
  md << "\nErrors are block-average standard errors over the window (replica errors where seeds repeat). Collision "
        "frequencies, spectra and per-impact averages count real impacts only (a normal approach of at least 1 % of the "
        "wall's peak speed, the same in both engines); E_d counts all dissipation. m_b is the mass of the balls placed.\n\n";
  // The paper's findings, docs/model.md §9.1-9.4, first as a summary table.
  std::ostringstream fd;
  fd << "\n## The paper's findings (docs/model.md §9.1–9.4), per reading and engine\n\n";
  std::ostringstream sm;
  sm << "## Summary: under which reading do the paper's findings hold?\n\n"
     << "Each finding holds (every part's 95 % interval inside the band the paper's words allow), fails (a part's "
        "interval outside it) or cannot tell (neither); the sections below give every part.\n\n"
     << "| reading | engine | p (E_d vs m_b) | 95 % interval | 9.1 E_d ∝ m_b | 9.2 f ∝ N | 9.3 head-on share | 9.4 energy per impact |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (const std::string& rd : readings_of(pts))
    for (EngineKind e : engines_in(pts, rd)) {
      if (!tests_findings(study, rd)) continue;
      const Findings F = findings_of(study, pts, rd, e);
      fd << "### " << rd << ", " << engine_name(e) << " engine\n\n";
      for (const Verdict* v : {&F.v91, &F.v92, &F.v93, &F.v94}) fd << "- " << v->text << "\n";
      fd << "\n";
      const LogLogFit lf = slope_of(pts, rd, e);
      sm << "| " << rd << " | " << engine_name(e) << " | " << f("%.3f", lf.p) << " | [" << f("%.3f", lf.p_lo) << ", "
         << f("%.3f", lf.p_hi) << "]";
      for (const Verdict* v : {&F.v91, &F.v92, &F.v93, &F.v94}) sm << " | **" << v->word() << "**: " << v->reason;
      sm << " |\n";
    }
  sm << "\nThe sections below give the numbers behind each verdict.\n\n";
  bool any_findings = false;  // a study of another mill tests none of the paper's findings
  for (const Reading& r : study.readings) any_findings |= r.findings;
  if (any_findings) md << sm.str();
  md << proportionality_section(study, pts);
  bool both = false;
  for (const std::string& rd : readings_of(pts)) both |= engines_in(pts, rd).size() == 2;
  if (both) md << cross_engine_section(pts);
  if (any_findings) md << fd.str();
  md << users_words_section(pts) << cost_section(cells, results, study_wall_s);
  const std::string report = md.str();
  std::ofstream(fs::path(dir) / "report.md") << report;
  write_study_h5(study, cells, results, dir, report);
  return report;
}



}  // namespace millsim::compare

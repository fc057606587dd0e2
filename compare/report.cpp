#include "compare/report.hpp"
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
      p.head_on += s->E_d_head_on_W / n;
      p.glancing += s->E_d_glancing_W / n;
      p.ball_ball += s->E_d_ball_ball_W / n;
      p.ball_wall += s->E_d_ball_wall_W / n;
      p.long_contacts += s->E_d_long_contacts_W / n;
      p.frac_above_1e5 += s->impacts_fraction_above_1e5_J / n;
      p.frac_above_1e2 += s->impacts_fraction_above_1e2_J / n;
      const double imp = static_cast<double>(s->impacts);
      p.glancing_impact_share += (imp > 0 ? 1.0 - static_cast<double>(s->impacts_head_on) / imp : NAN) / n;
    }
    pts.push_back(p);
  }
  return pts;
}

LogLogFit slope_of(const std::vector<Point>& pts, const std::string& reading, EngineKind engine, double d) {
  std::vector<double> x, y, err;
  for (const Point& p : pts)
    if (p.reading == reading && p.engine == engine && (d <= 0 || p.diameter_mm == d) && p.E_d > 0)
      x.push_back(p.ball_mass_g), y.push_back(p.E_d), err.push_back(p.E_d_err);
  if (x.size() < 2) return LogLogFit{NAN, NAN, NAN, NAN, static_cast<int>(x.size()), NAN, false};
  return fit_log_log(x, y, err);
}

namespace {

namespace fs = std::filesystem;

/// cells.csv: one row per cell, in the study's order.
void write_cells_csv(const std::string& dir, const std::vector<Cell>& cells, const std::vector<CellResult>& results) {
  std::ofstream csv(fs::path(dir) / "cells.csv");
  const char* cols[] = {"n_balls", "E_d_W", "E_d_stderr_W", "E_d_head_on_W", "E_d_glancing_W", "E_d_ball_ball_W",
                        "E_d_ball_wall_W", "E_d_long_contacts_W", "collision_rate_per_s", "collision_rate_stderr_per_s",
                        "impacts", "impacts_below_real_speed", "impacts_flagged_tc_elastic", "impacts_flagged_reload", "E_d_flagged_tc_elastic_W",
                        "E_d_flagged_reload_W", "mean_impact_energy_J", "mean_impact_energy_stderr_J",
                        "head_on_dissipation_share", "head_on_dissipation_share_stderr", "impacts_fraction_above_1e-5_J",
                        "impacts_fraction_above_1e-2_J", "mb_over_E_d_kg_per_W", "mb_over_E_d_head_on_kg_per_W",
                        "mb_over_E_d_glancing_kg_per_W", "ledger_residual_rel"};  // no wall time: the table is the same wherever a cell ran
  csv << "reading,engine,diameter_mm,ball_mass_g,powder_mass_g,charge_ratio,restitution,seed";
  for (const char* c : cols) csv << "," << c;
  csv << ",key\n";
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const Cell& c = cells[k];
    csv << c.reading << "," << engine_name(c.engine) << "," << c.diameter_mm << "," << c.ball_mass_g << "," << c.powder_mass_g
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
  std::vector<double> d, mb, mp, e, seed;
  std::vector<std::vector<double>> ef, af;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    reading.push_back(cells[k].reading);
    engine.push_back(engine_name(cells[k].engine));
    key.push_back(cells[k].key);
    d.push_back(cells[k].diameter_mm);
    mb.push_back(cells[k].ball_mass_g);
    mp.push_back(cells[k].powder_mass_g);
    e.push_back(cells[k].restitution);
    seed.push_back(static_cast<double>(cells[k].seed));
    ef.push_back(results[k].energy_fraction);
    af.push_back(results[k].angle_dissipation_fraction);
  }
  t.text = {{"reading", reading}, {"engine", engine}, {"key", key}};
  t.numbers = {{"diameter_mm", d}, {"ball_mass_g", mb}, {"powder_mass_g", mp}, {"restitution", e}, {"seed", seed}};
  for (const char* col : {"n_balls", "E_d_W", "E_d_stderr_W", "E_d_head_on_W", "E_d_glancing_W", "E_d_ball_ball_W",
                          "E_d_ball_wall_W", "collision_rate_per_s", "mb_over_E_d_kg_per_W", "mb_over_E_d_head_on_kg_per_W",
                          "mb_over_E_d_glancing_kg_per_W", "collision_rate_stderr_per_s", "mean_impact_energy_J",
                          "head_on_dissipation_share", "head_on_dissipation_share_stderr", "impacts", "wall_time_s"}) {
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

/// "E_d ∝ m_b?" per reading and engine, pooled and per size.
std::string proportionality_section(const Study& study, const std::vector<Point>& pts) {
  std::ostringstream md;
  md << "## Is E_d proportional to the total ball mass m_b?\n\n"
     << "Log-log slope p of E_d against m_b, each point weighted by its error, with its 95 % interval (the unweighted "
        "slope beside it); the verdict passes when the interval contains 1 and |p - 1| <= "
     << study.tolerance << ", and is not testable with fewer than 3 loads. k is the fit E_d = k m_b through the origin.\n\n";
  md << "| reading | engine | sizes | p | 95 % interval | p unweighted | k (W/g) | R² | verdict |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& rd : readings_of(pts))
    for (EngineKind e : study.engines) {
      auto row = [&](double d) {
        const LogLogFit lf = slope_of(pts, rd, e, d);
        std::vector<double> x, y;
        for (const Point& p : pts)
          if (p.reading == rd && p.engine == e && (d <= 0 || p.diameter_mm == d)) x.push_back(p.ball_mass_g), y.push_back(p.E_d);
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
    for (EngineKind e : study.engines)
      md << "- " << rd << ", " << engine_name(e) << " engine: " << proportionality_verdict(slope_of(pts, rd, e), study.tolerance).text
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

/// A finding's verdict: "holds", "fails", or "not testable (why)".
std::string finding(bool testable, bool ok, const std::string& why_not) {
  return !testable ? "not testable (" + why_not + ")" : ok ? "holds" : "fails";
}

bool has_size(const std::vector<double>& sizes, double d) {
  return std::any_of(sizes.begin(), sizes.end(), [&](double s) { return std::fabs(s - d) < 0.01; });
}

/// The paper's findings (docs/model.md §9.1-9.4) for one reading and engine: the four verdicts and
/// the lines giving their numbers.
std::array<std::string, 4> findings_of(const Study& study, const std::vector<Point>& pts, const std::string& rd, EngineKind e,
                                       std::ostringstream& fd) {
  std::array<std::string, 4> v;
  const auto sizes = sizes_of(pts);
  auto mine = [&](const Point& p) { return p.reading == rd && p.engine == e; };
  // 9.1: proportional and nearly independent of size: per-size k within a factor 1.3.
  double kmin = 1e300, kmax = 0;
  int sizes_with_cells = 0;
  for (double d : sizes) {
    std::vector<double> x, y;
    for (const Point& p : pts)
      if (mine(p) && p.diameter_mm == d) x.push_back(p.ball_mass_g), y.push_back(p.E_d);
    if (x.empty()) continue;
    const double k = fit_through_origin(x, y).k;
    kmin = std::min(kmin, k), kmax = std::max(kmax, k), ++sizes_with_cells;
  }
  const Verdict pooled = proportionality_verdict(slope_of(pts, rd, e), study.tolerance);
  v[0] = finding(pooled.testable && sizes_with_cells >= 2, pooled.proportional && kmax <= 1.3 * kmin,
                 !pooled.testable ? "fewer than 3 loads" : "one ball size");
  fd << "- 9.1 E_d ∝ m_b, nearly independent of ball size: **" << v[0] << "** (" << pooled.text << "; E_d/m_b from "
     << f("%.3g", kmin) << " to " << f("%.3g", kmax) << " W/g across " << sizes_with_cells << " size(s), allowed spread 1.3x)\n";
  // 9.2: collision frequency ∝ number of balls.
  std::vector<double> nb, fr, fe;
  for (const Point& p : pts)
    if (mine(p) && p.collision_rate > 0) nb.push_back(p.n_balls), fr.push_back(p.collision_rate), fe.push_back(p.collision_rate_err);
  const bool distinct = std::set<double>(nb.begin(), nb.end()).size() >= 3;
  if (distinct) {
    const LogLogFit lf = fit_log_log(nb, fr, fe);
    const bool ok = lf.p_lo <= 1 + study.tolerance && lf.p_hi >= 1 - study.tolerance && std::fabs(lf.p - 1) <= study.tolerance;
    v[1] = finding(true, ok, "");
    fd << "- 9.2 collision frequency (real impacts) ∝ number of balls: **" << v[1] << "** (log-log slope " << f("%.3f", lf.p)
       << " weighted, 95 % interval [" << f("%.3f", lf.p_lo) << ", " << f("%.3f", lf.p_hi) << "], unweighted "
       << f("%.3f", lf.p_unweighted) << ")\n";
  } else {
    v[1] = finding(false, false, "fewer than 3 ball counts");
    fd << "- 9.2 collision frequency ∝ number of balls: **" << v[1] << "**\n";
  }
  // 9.3: head-on share grows with size, ~10 % at the largest; most impacts glancing.
  std::vector<double> share, share_sizes;
  double glancing = 0;
  int ng = 0;
  for (double d : sizes) {
    double s = 0;
    int n = 0;
    for (const Point& p : pts)
      if (mine(p) && p.diameter_mm == d && p.E_d > 0) s += p.head_on_share, ++n;
    for (const Point& p : pts)
      if (mine(p) && p.diameter_mm == d && std::isfinite(p.glancing_impact_share)) glancing += p.glancing_impact_share, ++ng;
    if (n) share.push_back(s / n), share_sizes.push_back(d);
  }
  bool grows = true;
  for (std::size_t k = 1; k < share.size(); ++k) grows &= share[k] >= share[k - 1] - 0.01;
  v[2] = finding(share.size() >= 2, grows && !share.empty() && share.back() <= 0.2 && glancing / std::max(ng, 1) > 0.5,
                 "one ball size");
  fd << "- 9.3 head-on share of E_d grows with ball size towards ~10 %, most impacts glancing: **" << v[2] << "** (head-on share";
  for (std::size_t k = 0; k < share.size(); ++k) fd << (k ? ", " : " ") << share_sizes[k] << " mm " << f("%.1f %%", 100 * share[k]);
  fd << "; glancing impacts " << f("%.0f %%", 100 * glancing / std::max(ng, 1)) << " of all real impacts)\n";
  // 9.4: energy per impact by size; it speaks of the smallest and the largest balls.
  std::string detail;
  bool ok94 = true;
  for (double d : sizes) {
    double a5 = 0, a2 = 0;
    int n = 0;
    for (const Point& p : pts)
      if (mine(p) && p.diameter_mm == d) a5 += p.frac_above_1e5, a2 += p.frac_above_1e2, ++n;
    if (!n) continue;
    a5 /= n, a2 /= n;
    detail += (detail.empty() ? "" : "; ") + f("%g mm: ", d) + f("%.1f %% above 1e-5 J, ", 100 * a5) + f("%.2f %% above 1e-2 J", 100 * a2);
    if (std::fabs(d - 2.36) < 0.01) ok94 &= a5 < 0.5;
    if (std::fabs(d - 3.16) < 0.01 || std::fabs(d - 4.76) < 0.01) ok94 &= a2 < 0.01;
    if (std::fabs(d - 9.52) < 0.01) ok94 &= a2 > 0;
  }
  const bool testable94 = has_size(sizes, 2.36) && has_size(sizes, 9.52);
  v[3] = finding(testable94, ok94, std::string("the study has no ") + (has_size(sizes, 2.36) ? "" : "2.36 mm ") +
                                       (!has_size(sizes, 2.36) && !has_size(sizes, 9.52) ? "or " : "") +
                                       (has_size(sizes, 9.52) ? "" : "9.52 mm ") + "balls");
  fd << "- 9.4 energy per impact mostly < 1e-5 J at 2.36 mm, < 1e-2 J at 3.16 and 4.76 mm, some > 1e-2 J at 9.52 mm: **" << v[3]
     << "** (" << detail << ")\n\n";
  return v;
}

}  // namespace

/// What the study cost: its wall time, and the cells' wall time per reading and engine.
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
  md << "millsim " << kVersion << "; " << cells.size() << " cells (" << study.readings.size() << " reading(s) x "
     << study.diameters_mm.size() << " sizes x " << study.loads.size() << " loads x " << study.seeds.size()
     << " seed(s) x " << study.engines.size() << " engine(s)); " << study.duration_s << " s simulated per cell, window from "
     << study.warmup_s << " s; restitution "
     << (study.restitution_model == RestitutionModel::fixed ? "fixed e = " + f("%.2f", study.restitution)
                                                            : "coverage model on [" + f("%.2f", study.e_min) + ", " +
                                                                  f("%.2f", study.e_max) + "]")
     << ". Errors are block-average standard errors over the window (replica errors where seeds repeat). Collision "
        "frequencies, spectra and per-impact averages count real impacts only (a normal approach of at least 1 % of the wall's peak speed, the same in both engines); "
        "E_d counts all dissipation.\n\n";
  // The paper's findings, docs/model.md §9.1-9.4, first as a summary table.
  std::ostringstream fd;
  fd << "\n## The paper's findings (docs/model.md §9.1–9.4), per reading and engine\n\n";
  std::ostringstream sm;
  sm << "## Summary: under which reading do the paper's findings hold?\n\n"
     << "| reading | engine | p (E_d vs m_b) | 95 % interval | 9.1 E_d ∝ m_b | 9.2 f ∝ N | 9.3 head-on share | 9.4 energy per impact |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (const std::string& rd : readings_of(pts))
    for (EngineKind e : study.engines) {
      fd << "### " << rd << ", " << engine_name(e) << " engine\n\n";
      const auto v = findings_of(study, pts, rd, e, fd);
      const LogLogFit lf = slope_of(pts, rd, e);
      sm << "| " << rd << " | " << engine_name(e) << " | " << f("%.3f", lf.p) << " | [" << f("%.3f", lf.p_lo) << ", "
         << f("%.3f", lf.p_hi) << "] | " << v[0] << " | " << v[1] << " | " << v[2] << " | " << v[3] << " |\n";
    }
  sm << "\nThe sections below give the numbers behind each verdict.\n\n";
  md << sm.str() << proportionality_section(study, pts);
  const bool both = std::find(study.engines.begin(), study.engines.end(), EngineKind::soft) != study.engines.end() &&
                    std::find(study.engines.begin(), study.engines.end(), EngineKind::event) != study.engines.end();
  if (both) md << cross_engine_section(pts);
  md << fd.str() << cost_section(cells, results, study_wall_s);
  const std::string report = md.str();
  std::ofstream(fs::path(dir) / "report.md") << report;
  write_study_h5(study, cells, results, dir, report);
  return report;
}



}  // namespace millsim::compare

#include "compare/report.hpp"
#include "engines/make_engine.hpp"

#include "io/table_file.hpp"
#include "millsim/version.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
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
    std::vector<std::size_t> group;
    for (std::size_t b = a; b < cells.size(); ++b)
      if (!used[b] && same_group(cells[a], cells[b])) group.push_back(b), used[b] = true;
    const Cell& c = cells[a];
    Point p{c.reading, c.engine, c.diameter_mm, c.ball_mass_g, c.powder_mass_g, c.restitution};
    p.n_seeds = static_cast<int>(group.size());
    double block_var = 0;
    std::vector<double> eds;
    for (std::size_t k : group) {
      const RunSummary& s = results[k].summary;
      const double n = static_cast<double>(group.size());
      p.n_balls += static_cast<double>(s.n_balls) / n;
      p.E_d += s.E_d_W / n;
      eds.push_back(s.E_d_W);
      block_var += std::pow(s.E_d_stderr_W, 2) / (n * n);
      p.head_on += s.E_d_head_on_W / n;
      p.glancing += s.E_d_glancing_W / n;
      p.ball_ball += s.E_d_ball_ball_W / n;
      p.ball_wall += s.E_d_ball_wall_W / n;
      p.long_contacts += s.E_d_long_contacts_W / n;
      p.collision_rate += s.collision_rate_per_s / n;
      p.frac_above_1e5 += s.impacts_fraction_above_1e5_J / n;
      p.frac_above_1e2 += s.impacts_fraction_above_1e2_J / n;
      p.mean_impact_energy += s.mean_impact_energy_J / n;
      const double imp = static_cast<double>(s.impacts);
      p.glancing_impact_share += (imp > 0 ? 1.0 - static_cast<double>(s.impacts_head_on) / imp : NAN) / n;
    }
    if (eds.size() >= 2) {
      double var = 0;
      for (double e : eds) var += (e - p.E_d) * (e - p.E_d);
      p.E_d_err = std::sqrt(var / static_cast<double>(eds.size() - 1) / static_cast<double>(eds.size()));
    } else {
      p.E_d_err = std::sqrt(block_var);
    }
    pts.push_back(p);
  }
  return pts;
}

LogLogFit slope_of(const std::vector<Point>& pts, const std::string& reading, EngineKind engine, double d) {
  std::vector<double> x, y;
  for (const Point& p : pts)
    if (p.reading == reading && p.engine == engine && (d <= 0 || p.diameter_mm == d) && p.E_d > 0)
      x.push_back(p.ball_mass_g), y.push_back(p.E_d);
  if (x.size() < 2) return LogLogFit{NAN, NAN, NAN, NAN, static_cast<int>(x.size())};
  return fit_log_log(x, y);
}

std::string write_report(const Study& study, const std::vector<Cell>& cells, const std::vector<CellResult>& results,
                         const std::string& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  // cells.csv: one row per cell, in the study's order.
  {
    std::ofstream csv(fs::path(dir) / "cells.csv");
    const char* cols[] = {"n_balls", "E_d_W", "E_d_stderr_W", "E_d_head_on_W", "E_d_glancing_W", "E_d_ball_ball_W",
                          "E_d_ball_wall_W", "E_d_long_contacts_W", "collision_rate_per_s", "impacts",
                          "head_on_dissipation_share", "impacts_fraction_above_1e-5_J", "impacts_fraction_above_1e-2_J",
                          "mb_over_E_d_kg_per_W", "mb_over_E_d_head_on_kg_per_W", "mb_over_E_d_glancing_kg_per_W",
                          "ledger_residual_rel"};  // no wall time: the table is the same wherever a cell ran
    csv << "reading,engine,diameter_mm,ball_mass_g,powder_mass_g,charge_ratio,restitution,seed";
    for (const char* c : cols) csv << "," << c;
    csv << ",key\n";
    for (std::size_t k = 0; k < cells.size(); ++k) {
      const Cell& c = cells[k];
      csv << c.reading << "," << engine_name(c.engine) << "," << c.diameter_mm << "," << c.ball_mass_g << ","
          << c.powder_mass_g << "," << (c.powder_mass_g > 0 ? c.ball_mass_g / c.powder_mass_g : NAN) << ","
          << c.restitution << "," << c.seed;
      for (const char* col : cols) csv << "," << f("%.10g", results[k].summary.number(col));
      csv << "," << c.key << "\n";
    }
  }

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
     << ". Errors are block-average standard errors over the window (replica errors where seeds repeat).\n\n";

  // Proportionality verdicts.
  md << "## Is E_d proportional to the total ball mass m_b?\n\n"
     << "Log-log slope p of E_d against m_b with its 95 % interval; the verdict passes when the interval contains 1 and "
     << "|p - 1| <= " << study.tolerance << ". k is the fit E_d = k m_b through the origin.\n\n";
  md << "| reading | engine | sizes | p | 95 % interval | k (W/g) | R² | verdict |\n|---|---|---|---|---|---|---|---|\n";
  std::map<std::pair<std::string, int>, bool> pooled_pass;
  for (const std::string& rd : readings_of(pts))
    for (EngineKind e : study.engines) {
      auto row = [&](double d) {
        const LogLogFit lf = slope_of(pts, rd, e, d);
        std::vector<double> x, y;
        for (const Point& p : pts)
          if (p.reading == rd && p.engine == e && (d <= 0 || p.diameter_mm == d)) x.push_back(p.ball_mass_g), y.push_back(p.E_d);
        const OriginFit of = x.empty() ? OriginFit{} : fit_through_origin(x, y);
        const Verdict v = proportionality_verdict(lf, study.tolerance);
        if (d <= 0) pooled_pass[{rd, static_cast<int>(e)}] = v.proportional;
        md << "| " << rd << " | " << engine_name(e) << " | " << (d <= 0 ? std::string("all") : f("%g mm", d)) << " | "
           << f("%.3f", lf.p) << " | [" << f("%.3f", lf.p_lo) << ", " << f("%.3f", lf.p_hi) << "] | " << f("%.4g", of.k)
           << " | " << f("%.4f", of.r2) << " | " << (v.proportional ? "**PASS**" : "**FAIL**") << " |\n";
      };
      row(0);
      for (double d : sizes_of(pts)) row(d);
    }
  md << "\n";
  for (const std::string& rd : readings_of(pts))
    for (EngineKind e : study.engines)
      md << "- " << rd << ", " << engine_name(e) << " engine: "
         << proportionality_verdict(slope_of(pts, rd, e), study.tolerance).text << "\n";

  // Cross-engine agreement.
  const bool both = std::find(study.engines.begin(), study.engines.end(), EngineKind::soft) != study.engines.end() &&
                    std::find(study.engines.begin(), study.engines.end(), EngineKind::event) != study.engines.end();
  if (both) {
    md << "\n## How far do the engines agree?\n\n"
       << "Ratio E_d(event) / E_d(soft) per cell with its 1-sigma uncertainty; 'differs' where it is more than 2 sigma "
          "from 1, with the impact class whose dissipation differs most. Collision frequencies side by side.\n\n";
    md << "| reading | d (mm) | m_b (g) | m_p (g) | E_d soft (W) | E_d event (W) | ratio | | largest difference | "
          "f soft (1/s) | f event (1/s) | energy per impact soft / event (J) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& rd : readings_of(pts)) {
      double lo = 1e300, hi = -1e300;
      for (const Point& s : pts) {
        if (s.reading != rd || s.engine != EngineKind::soft) continue;
        const Point* ev = find_point(pts, rd, EngineKind::event, s.diameter_mm, s.ball_mass_g, s.powder_mass_g);
        if (!ev || s.E_d <= 0) continue;
        const double ratio = ev->E_d / s.E_d;
        const double sig = ratio * std::hypot(s.E_d_err / s.E_d, ev->E_d > 0 ? ev->E_d_err / ev->E_d : 0.0);
        lo = std::min(lo, ratio), hi = std::max(hi, ratio);
        const bool differs = std::fabs(ratio - 1) > 2 * sig;
        std::string where = "-";
        if (differs) {
          const std::tuple<const char*, double, double> parts[] = {{"ball-ball", s.ball_ball, ev->ball_ball},
                                                                   {"ball-wall", s.ball_wall, ev->ball_wall},
                                                                   {"head-on (<30°)", s.head_on, ev->head_on},
                                                                   {"glancing", s.glancing, ev->glancing},
                                                                   {"soft contacts > 2 t_c", s.long_contacts, ev->long_contacts}};
          double best = -1;
          for (const auto& [name, a, b] : parts)
            if (std::fabs(b - a) > best) best = std::fabs(b - a), where = std::string(name) + " " + f("%+.3g W", b - a);
        }
        md << "| " << rd << " | " << s.diameter_mm << " | " << s.ball_mass_g << " | " << s.powder_mass_g << " | "
           << f("%.4g", s.E_d) << " ± " << f("%.2g", s.E_d_err) << " | " << f("%.4g", ev->E_d) << " ± "
           << f("%.2g", ev->E_d_err) << " | " << f("%.3f", ratio) << " ± " << f("%.3f", sig) << " | "
           << (differs ? "differs" : "agrees") << " | " << where << " | " << f("%.4g", s.collision_rate) << " | "
           << f("%.4g", ev->collision_rate) << " | " << f("%.3g", s.mean_impact_energy) << " / "
           << f("%.3g", ev->mean_impact_energy) << " |\n";
      }
      if (lo <= hi) md << "\n" << rd << ": E_d(event)/E_d(soft) ranges from " << f("%.3f", lo) << " to " << f("%.3f", hi) << ".\n\n";
    }
  }

  // The paper's findings, DESIGN §9.1-9.4.
  std::ostringstream fd;
  std::map<std::pair<std::string, int>, std::array<std::string, 4>> verdicts;
  fd << "\n## The paper's findings (DESIGN §9.1–9.4), per reading and engine\n\n";
  const auto sizes = sizes_of(pts);
  for (const std::string& rd : readings_of(pts))
    for (EngineKind e : study.engines) {
      fd << "### " << rd << ", " << engine_name(e) << " engine\n\n";
      // 9.1: proportional and nearly independent of size: per-size k within a factor 1.3
      double kmin = 1e300, kmax = 0;
      for (double d : sizes) {
        std::vector<double> x, y;
        for (const Point& p : pts)
          if (p.reading == rd && p.engine == e && p.diameter_mm == d) x.push_back(p.ball_mass_g), y.push_back(p.E_d);
        if (x.empty()) continue;
        const double k = fit_through_origin(x, y).k;
        kmin = std::min(kmin, k), kmax = std::max(kmax, k);
      }
      const bool p91 = pooled_pass[{rd, static_cast<int>(e)}] && kmax <= 1.3 * kmin;
      verdicts[{rd, static_cast<int>(e)}][0] = p91 ? "holds" : "fails";
      fd << "- 9.1 E_d ∝ m_b, nearly independent of ball size: " << (p91 ? "**holds**" : "**fails**") << " ("
         << proportionality_verdict(slope_of(pts, rd, e), study.tolerance).text << "; E_d/m_b from " << f("%.3g", kmin)
         << " to " << f("%.3g", kmax) << " W/g across sizes, allowed spread 1.3x)\n";
      // 9.2: collision frequency ∝ number of balls
      std::vector<double> nb, fr;
      for (const Point& p : pts)
        if (p.reading == rd && p.engine == e && p.collision_rate > 0) nb.push_back(p.n_balls), fr.push_back(p.collision_rate);
      if (nb.size() >= 3) {
        const LogLogFit lf = fit_log_log(nb, fr);
        const bool ok = lf.p_lo <= 1 + study.tolerance && lf.p_hi >= 1 - study.tolerance && std::fabs(lf.p - 1) <= study.tolerance;
        verdicts[{rd, static_cast<int>(e)}][1] = ok ? "holds" : "fails";
        fd << "- 9.2 collision frequency ∝ number of balls: " << (ok ? "**holds**" : "**fails**") << " (log-log slope "
           << f("%.3f", lf.p) << ", 95 % interval [" << f("%.3f", lf.p_lo) << ", " << f("%.3f", lf.p_hi) << "])\n";
      }
      // 9.3: head-on share grows with size, ~10 % at the largest; most impacts glancing
      std::vector<double> share;
      double glancing = 0;
      int ng = 0;
      for (double d : sizes) {
        double s = 0;
        int n = 0;
        for (const Point& p : pts)
          if (p.reading == rd && p.engine == e && p.diameter_mm == d && p.E_d > 0) s += p.head_on / p.E_d, ++n;
        for (const Point& p : pts)
          if (p.reading == rd && p.engine == e && p.diameter_mm == d && std::isfinite(p.glancing_impact_share))
            glancing += p.glancing_impact_share, ++ng;
        share.push_back(n ? s / n : NAN);
      }
      if (share.size() >= 2) {
        bool grows = true;
        for (std::size_t k = 1; k < share.size(); ++k) grows &= share[k] >= share[k - 1] - 0.01;
        const bool ok = grows && share.back() <= 0.2 && glancing / std::max(ng, 1) > 0.5;
        verdicts[{rd, static_cast<int>(e)}][2] = ok ? "holds" : "fails";
        fd << "- 9.3 head-on share of E_d grows with ball size towards ~10 %, most impacts glancing: "
           << (ok ? "**holds**" : "**fails**") << " (head-on share";
        for (std::size_t k = 0; k < sizes.size(); ++k) fd << (k ? ", " : " ") << sizes[k] << " mm " << f("%.1f %%", 100 * share[k]);
        fd << "; glancing impacts " << f("%.0f %%", 100 * glancing / std::max(ng, 1)) << " of all)\n";
      }
      // 9.4: energy per impact by size
      std::string detail;
      bool ok94 = true, any94 = false;
      for (double d : sizes) {
        double a5 = 0, a2 = 0;
        int n = 0;
        for (const Point& p : pts)
          if (p.reading == rd && p.engine == e && p.diameter_mm == d) a5 += p.frac_above_1e5, a2 += p.frac_above_1e2, ++n;
        if (!n) continue;
        a5 /= n, a2 /= n;
        detail += (detail.empty() ? "" : "; ") + f("%g mm: ", d) + f("%.1f %% above 1e-5 J, ", 100 * a5) +
                  f("%.2f %% above 1e-2 J", 100 * a2);
        if (std::fabs(d - 2.36) < 0.01) ok94 &= a5 < 0.5, any94 = true;
        if (std::fabs(d - 3.16) < 0.01 || std::fabs(d - 4.76) < 0.01) ok94 &= a2 < 0.01, any94 = true;
        if (std::fabs(d - 9.52) < 0.01) ok94 &= a2 > 0, any94 = true;
      }
      if (any94) verdicts[{rd, static_cast<int>(e)}][3] = ok94 ? "holds" : "fails";
      if (any94)
        fd << "- 9.4 energy per impact mostly < 1e-5 J at 2.36 mm, < 1e-2 J at 3.16 and 4.76 mm, some > 1e-2 J at 9.52 mm: "
           << (ok94 ? "**holds**" : "**fails**") << " (" << detail << ")\n";
      fd << "\n";
    }
  {  // the summary: each reading's slopes and findings side by side
    std::ostringstream sm;
    sm << "## Summary: under which reading do the paper's findings hold?\n\n"
       << "| reading | engine | p (E_d vs m_b) | 95 % interval | 9.1 E_d ∝ m_b | 9.2 f ∝ N | 9.3 head-on share | 9.4 energy per impact |\n"
       << "|---|---|---|---|---|---|---|---|\n";
    for (const std::string& rd : readings_of(pts))
      for (EngineKind e : study.engines) {
        const LogLogFit lf = slope_of(pts, rd, e);
        const auto& v = verdicts[{rd, static_cast<int>(e)}];
        sm << "| " << rd << " | " << engine_name(e) << " | " << f("%.3f", lf.p) << " | [" << f("%.3f", lf.p_lo) << ", "
           << f("%.3f", lf.p_hi) << "] | " << (v[0].empty() ? "-" : v[0]) << " | " << (v[1].empty() ? "-" : v[1]) << " | "
           << (v[2].empty() ? "-" : v[2]) << " | " << (v[3].empty() ? "-" : v[3]) << " |\n";
      }
    sm << "\nThe sections below give the numbers behind each verdict.\n\n";
    const std::string body = md.str();
    const auto cut = body.find("## Is E_d proportional");
    md.str(body.substr(0, cut) + sm.str() + body.substr(cut) + fd.str());
  }
  const std::string report = md.str();
  std::ofstream(fs::path(dir) / "report.md") << report;

  // study.h5: the table and the spectra, for the figures.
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
                          "mb_over_E_d_glancing_kg_per_W", "wall_time_s"}) {
    std::vector<double> v;
    for (const auto& r : results) v.push_back(r.summary.number(col));
    t.numbers.emplace_back(col, v);
  }
  t.numbers.emplace_back("energy_edges_J", results.empty() ? std::vector<double>{} : results[0].energy_edges_J);
  t.numbers.emplace_back("angle_edges_deg", results.empty() ? std::vector<double>{} : results[0].angle_edges_deg);
  t.rows = {{"energy_fraction", ef}, {"angle_dissipation_fraction", af}};
  write_table_file((fs::path(dir) / "study.h5").string(), "cells", t,
                   {{"millsim_version", kVersion}, {"study", study.name}, {"report_md", report}});
  return report;
}

}  // namespace millsim::compare

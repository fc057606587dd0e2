#include "app/bench.hpp"

#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "run/driver.hpp"
#include "core/scene_loader.hpp"

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <gsl/gsl_fit.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace millsim {

namespace {

struct CountSink final : ImpactSink {
  std::size_t n = 0;
  void consume(std::span<const Impact> im) override { n += im.size(); }
};

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

double extra(const EngineCounters& c, const std::string& key) {
  for (const auto& [k, v] : c.extra)
    if (k == key) return v;
  return 0;
}

std::vector<EngineKind> engines_of(const std::string& which) {
  if (which == "both") return {EngineKind::soft, EngineKind::event};
  return {parse_engine_kind(which)};
}

/// One scaling point, measured in a child process so that its peak RSS is its own.
struct ScalePoint {
  int balls = 0;
  double wall_per_sim = 0, rate = 0, peak_mb = 0;  // rate: ns per ball-step (soft) or events/s (event)
};

ScalePoint measure_scaling(EngineKind kind, const std::string& scene_path, int n_balls) {
  // 2.36 mm balls in one larger vial, the SPEX vial scaled by (5000/924)^(1/3) = 1.756 in
  // length (66.7 mm x 100 mm), so that 5000 balls fill it as 924 fill the SPEX vial (9.8 % by
  // volume); the motion is the SPEX motion. Fewer balls fly in the same vial.
  const double scale = std::cbrt(5000 / 924.0);
  char dia[64], len[64], mass[64];
  std::snprintf(dia, sizeof dia, "vial.diameter_mm=%.6f", 38.0 * scale);
  std::snprintf(len, sizeof len, "vial.length_mm=%.6f", 57.0 * scale);
  Balls ball;  // steel (the default density), 2.36 mm
  ball.radius_m = 1.18e-3;
  std::snprintf(mass, sizeof mass, "balls.total_mass_g=%.9g", n_balls * ball.ball_mass_kg() * 1e3);
  const Scene s = load_scene_file(scene_path, {"balls.diameter_mm=2.36", mass, dia, len}).scene;
  const bool soft = kind == EngineKind::soft;
  const double warm = soft ? 0.01 : 0.05, window = soft ? 0.002 : 0.02;
  int fd[2];
  if (pipe(fd) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    auto engine = make_engine(kind, s);
    CountSink sink;
    engine->advance_to(warm, sink);
    const EngineCounters c0 = engine->counters();
    const auto t0 = std::chrono::steady_clock::now();
    engine->advance_to(warm + window, sink);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const EngineCounters c1 = engine->counters();
    ScalePoint p{s.balls.count, wall / window,
                 soft ? 1e9 * wall / (static_cast<double>(c1.steps - c0.steps) * s.balls.count)
                      : static_cast<double>(c1.events - c0.events) / wall,
                 peak_rss_mb()};
    const ssize_t w = write(fd[1], &p, sizeof p);
    _exit(w == sizeof p ? 0 : 1);
  }
  close(fd[1]);
  ScalePoint p;
  const ssize_t got = read(fd[0], &p, sizeof p);
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (got != sizeof p || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return {};
  return p;
}

void run_scaling(const BenchArgs& a) {
  std::printf("\nScaling: N balls of 2.36 mm in one larger vial (66.7 mm x 100 mm, the SPEX motion; 5000 balls fill "
              "9.8 %%), one child process per point (its own peak RSS); soft: 0.002 s after 0.01 s, event: 0.02 s after "
              "0.05 s.\n");
  for (EngineKind kind : engines_of(a.engines)) {
    const bool soft = kind == EngineKind::soft;
    std::printf("%-13s %7s %14s %14s %16s %12s\n", soft ? "soft-sphere" : "event-driven", "balls", "wall s/sim s",
                soft ? "ns/ball-step" : "Mevents/s", soft ? "" : "events/ball/s", "peak RSS MB");
    std::vector<double> logn, logc, logu;
    for (int n : {10, 100, 1000, 5000}) {
      const ScalePoint p = measure_scaling(kind, a.scene, n);
      if (p.balls == 0) {
        std::printf("%13s %7d  (the measurement failed)\n", "", n);
        continue;
      }
      std::printf("%13s %7d %14.4g %14.4g %16s %12.1f\n", "", p.balls, p.wall_per_sim, soft ? p.rate : 1e-6 * p.rate,
                  soft ? "" : std::to_string(static_cast<long>(p.rate * p.wall_per_sim / p.balls)).c_str(), p.peak_mb);
      std::fflush(stdout);
      logn.push_back(std::log(p.balls));
      logc.push_back(std::log(p.wall_per_sim));
      logu.push_back(std::log(soft ? p.rate : 1.0 / p.rate));  // cost per ball-step or per event
    }
    if (logn.size() >= 2) {
      // Log-log least squares. The cost of a simulated second also carries the physics (more
      // balls in the same vial collide more often); the cost per unit of work (ball-step or
      // event) is the algorithm's: exponent 0 there is linear scaling.
      auto slope = [&](const std::vector<double>& y) {
        double c0, c1, cov00, cov01, cov11, sumsq;
        gsl_fit_linear(logn.data(), 1, y.data(), 1, logn.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
        return c1;
      };
      std::printf("%13s growth exponent against N: wall s per sim s %.3f; cost per %s %.3f (0 = linear scaling)\n", "",
                  slope(logc), soft ? "ball-step" : "event", slope(logu));
    }
  }
}

/// One bench cell's engine at one thread count, measured over consecutive windows of one run
/// (this machine's timings scatter by +-25 % run to run).
struct Measured {
  std::unique_ptr<Engine> engine;
  CountSink sink;
  std::vector<double> rate;  // ns per ball-step (soft) or events per second (event)
  double best_wall_per_sim = 1e300, impacts_per_s = 0, tc_share = 0;
  double contact_steps = 0, ball_steps = 0;  // soft, over the timed windows: contacts handled per ball-step
};

/// The simulated time a cell's engine runs before its first window: --warmup, else its scene's.
double warmup_of(const BenchArgs& a, const Scene& s) { return a.warmup_s ? *a.warmup_s : s.run.warmup_s; }

/// One timed window of m's engine, into its figures.
void time_window(const BenchArgs& a, const Scene& s, bool soft, int rep, Measured& m) {
  const EngineCounters c0 = m.engine->counters();
  const std::size_t imp0 = m.sink.n;
  const auto t0 = std::chrono::steady_clock::now();
  m.engine->advance_to(warmup_of(a, s) + (rep + 1) * a.simulate_s, m.sink);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const EngineCounters c1 = m.engine->counters();
  m.best_wall_per_sim = std::min(m.best_wall_per_sim, wall / a.simulate_s);
  if (soft) {
    const double ball_steps = static_cast<double>(c1.steps - c0.steps) * s.balls.count;
    m.rate.push_back(1e9 * wall / ball_steps);
    for (const char* key : {"ball_ball_contact_steps", "wall_contact_steps"}) m.contact_steps += extra(c1, key) - extra(c0, key);
    m.ball_steps += ball_steps;
  } else {
    m.rate.push_back(static_cast<double>(c1.events - c0.events) / wall);
    m.impacts_per_s = static_cast<double>(m.sink.n - imp0) / wall;
    const double coll = extra(c1, "collisions") - extra(c0, "collisions");
    m.tc_share = coll > 0 ? (extra(c1, "tc_elastic_impacts") - extra(c0, "tc_elastic_impacts")) / coll : 0;
  }
}

/// The engine's table over the bench cells: the SPEX scene's four, and the planetary and mixer
/// mills' densest shipped cells when their scenes sit beside the SPEX scene. With several thread counts
/// (soft), one engine per count, their windows alternating.
void bench_engine(const BenchArgs& a, EngineKind kind) {
  struct BenchCell {
    std::string label, scene;
    std::vector<std::string> sets;
  };
  // The SPEX vial also with the mills' ball counts (100 of 4.76 mm; 4 and 2 of 10 mm), so that the
  // cost per ball-step compares at an equal number of balls, where a step's fixed part weighs alike;
  // the mills as shipped and at their densest shipped cells.
  std::vector<BenchCell> cells{{"2.36 mm / 50 g", a.scene, {"balls.diameter_mm=2.36", "balls.total_mass_g=50"}},
                               {"4.76 mm / 25 g", a.scene, {"balls.diameter_mm=4.76", "balls.total_mass_g=25"}},
                               {"SPEX, 100 balls", a.scene, {"balls.diameter_mm=4.76", "balls.count=100"}},
                               {"SPEX, 4 x 10 mm", a.scene, {"balls.diameter_mm=10", "balls.count=4"}},
                               {"SPEX, 2 x 10 mm", a.scene, {"balls.diameter_mm=10", "balls.count=2"}}};
  if (const std::string pm = (std::filesystem::path(a.scene).parent_path() / "planetary_pm100.toml").string();
      std::filesystem::exists(pm)) {
    cells.push_back({"PM 100, shipped", pm, {}});
    cells.push_back({"PM 100, 100 balls", pm, {"balls.count=100"}});
  }
  if (const std::string mm = (std::filesystem::path(a.scene).parent_path() / "mixer_mm400.toml").string();
      std::filesystem::exists(mm)) {
    cells.push_back({"MM 400, shipped", mm, {}});
    cells.push_back({"MM 400, 4 balls", mm, {"balls.count=4"}});
  }
  const bool soft = kind == EngineKind::soft;
  if (soft)
    std::printf("soft-sphere   %-17s %6s %7s %12s %10s %14s %14s %16s %9s %12s\n", "cell", "balls", "threads", "ns/ball-step",
                "median", "wall s/sim s", "steps/contact", "contacts/b-step", "speed-up", "peak RSS MB");
  else
    std::printf("event-driven  %-17s %6s %12s %10s %14s %12s %10s %12s\n", "cell", "balls", "Mevents/s", "median",
                "wall s/sim s", "impacts/s", "TC share", "peak RSS MB");
  const std::vector<unsigned> counts = soft ? a.threads : std::vector<unsigned>{1};
  for (const auto& c : cells) {
    Scene s = load_scene_file(c.scene, c.sets).scene;
    std::vector<Measured> runs(counts.size());
    for (std::size_t k = 0; k < counts.size(); ++k) {
      runs[k].engine = make_engine(kind, s);
      runs[k].engine->set_threads(counts[k]);
      runs[k].engine->advance_to(warmup_of(a, s), runs[k].sink);
    }
    for (int rep = 0; rep < a.repeats; ++rep)
      for (Measured& m : runs) time_window(a, s, soft, rep, m);
    for (std::size_t k = 0; k < runs.size(); ++k) {
      Measured& m = runs[k];
      std::sort(m.rate.begin(), m.rate.end());
      const double median = m.rate[m.rate.size() / 2];
      if (soft) {
        double spc = 0;
        for (const auto& [key, v] : m.engine->numerical_settings())
          if (key == "steps_per_ball_ball_contact") spc = v;
        std::printf("              %-17s %6d %7u %12.1f %10.1f %14.2f %14.1f %16.4f %9.2f %12.1f\n", c.label.c_str(),
                    s.balls.count, counts[k], m.rate.front(), median, m.best_wall_per_sim, spc, m.contact_steps / m.ball_steps,
                    runs[0].rate.front() / m.rate.front(), peak_rss_mb());
      } else {
        std::printf("              %-17s %6d %12.2f %10.2f %14.3f %12.3g %10.3f %12.1f\n", c.label.c_str(), s.balls.count,
                    1e-6 * m.rate.back(), 1e-6 * median, m.best_wall_per_sim, m.impacts_per_s, m.tc_share, peak_rss_mb());
      }
    }
    std::fflush(stdout);
  }
}

/// --paper-cells: the 12 paper cells under each engine, E_d with its error, the ledger and the
/// wall time, and the engines' ratio.
void bench_paper_cells(const BenchArgs& a) {
  const auto kinds = engines_of(a.engines);
  std::printf("\nPaper cells, %.2f s simulated (window from %.2f s); E_d in W with its block-average error:\n",
              a.paper_duration_s, 0.2 * a.paper_duration_s);
  std::printf("%8s %8s %6s", "d (mm)", "m_b (g)", "balls");
  for (EngineKind k : kinds)
    std::printf(" %10s %8s %11s %8s", (std::string("E_d ") + engine_name(k)).c_str(), "+-", "ledger rel", "wall s");
  if (kinds.size() == 2) std::printf(" %11s", "event/soft");
  std::printf("\n");
  for (const char* d : {"2.36", "3.16", "4.76", "9.52"})
    for (const char* m : {"12.5", "25", "50"}) {
      std::vector<std::string> o = window_overrides(a.paper_duration_s, 0.2 * a.paper_duration_s);
      o.push_back(std::string("balls.diameter_mm=") + d);
      o.push_back(std::string("balls.total_mass_g=") + m);
      Scene s = load_scene_file(a.scene, o).scene;
      std::printf("%8s %8s %6d", d, m, s.balls.count);
      std::vector<double> ed;
      for (EngineKind k : kinds) {
        auto engine = make_engine(k, s);
        RunOutcome r = run_engine(*engine, s, RunOptions{}, nullptr);
        ed.push_back(r.summary.E_d_W);
        std::printf(" %10.4g %8.2g %11.2e %8.1f", r.summary.E_d_W, r.summary.E_d_stderr_W, r.summary.ledger_residual_rel,
                    r.summary.wall_time_s);
        std::fflush(stdout);
      }
      if (ed.size() == 2) std::printf(" %11.3f", ed[1] / ed[0]);
      std::printf("\n");
      std::fflush(stdout);
    }
}

}  // namespace

int run_bench(const BenchArgs& a) {
  std::string threads;
  for (unsigned n : a.threads) threads += (threads.empty() ? "" : ", ") + std::to_string(n);
  std::printf("millsim bench on %s; soft-sphere on %s thread(s), event-driven on one\n", cpu_model().c_str(),
              threads.c_str());
  char warmup[64] = "each scene's run.warmup_s";
  if (a.warmup_s) std::snprintf(warmup, sizeof warmup, "%g s", *a.warmup_s);
  std::printf("Timed: %d consecutive windows of %g s simulated after a warm-up of %s; best and median.\n\n", a.repeats,
              a.simulate_s, warmup);
  for (EngineKind kind : engines_of(a.engines)) bench_engine(a, kind);
  if (a.scaling) run_scaling(a);
  if (a.paper_cells) bench_paper_cells(a);
  return 0;
}

}  // namespace millsim

#include "app/bench.hpp"

#include "core/engine.hpp"
#include "core/run.hpp"
#include "core/scene_loader.hpp"

#include <algorithm>
#include <chrono>
#include <vector>
#include <cstdio>
#include <fstream>
#include <string>
#include <sys/resource.h>
#include <unistd.h>

namespace millsim {

namespace {

struct NullSink final : ImpactSink {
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

}  // namespace

int run_bench(const BenchArgs& a) {
  std::printf("millsim bench on %s, one core (the engine is single-threaded)\n", cpu_model().c_str());
  std::printf("%-18s %6s %10s %8s %8s %14s %16s %12s\n", "cell", "balls", "steps", "ns/b-s", "median",
              "wall s/sim s", "steps/contact", "peak RSS MB");
  std::printf("%-18s %6s %10s %8s %8s %14s %16s %12s\n", "", "", "per rep", "(best)", "", "(best)", "", "");
  const struct { const char* label; const char* d; const char* m; } cells[] = {{"2.36 mm / 50 g", "2.36", "50"},
                                                                                 {"4.76 mm / 25 g", "4.76", "25"}};
  for (const auto& c : cells) {
    Scene s = load_scene_file(a.scene, {std::string("balls.diameter_mm=") + c.d, std::string("balls.total_mass_g=") + c.m})
                  .scene;
    // Time `repeats` consecutive windows of the same run; report the fastest and the median
    // (this machine's timings scatter by +-25 % from run to run).
    auto engine = make_engine(EngineKind::soft, s);
    NullSink sink;
    engine->advance_to(a.warmup_s, sink);  // let the balls spread before timing
    std::vector<double> ns;
    std::uint64_t steps = 0;
    double wall_per_sim = 0;
    for (int rep = 0; rep < a.repeats; ++rep) {
      const auto steps0 = engine->counters().steps;
      const auto t0 = std::chrono::steady_clock::now();
      engine->advance_to(a.warmup_s + (rep + 1) * a.simulate_s, sink);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      steps = engine->counters().steps - steps0;
      ns.push_back(1e9 * wall / (static_cast<double>(steps) * s.balls.count));
      wall_per_sim = std::max(wall_per_sim, wall / a.simulate_s);
    }
    std::sort(ns.begin(), ns.end());
    double spc = 0;
    for (const auto& [k, v] : engine->numerical_settings())
      if (k == "steps_per_ball_ball_contact") spc = v;
    std::printf("%-18s %6d %10llu %8.1f %8.1f %14.2f %16.1f %12.1f\n", c.label, s.balls.count,
                static_cast<unsigned long long>(steps), ns.front(), ns[ns.size() / 2],
                ns.front() * 1e-9 * s.balls.count * static_cast<double>(steps) / a.simulate_s, spc, peak_rss_mb());
  }
  if (a.paper_cells) {
    std::printf("\nPaper cells, soft-sphere engine, %.2f s simulated (window from %.2f s):\n", a.paper_duration_s,
                0.2 * a.paper_duration_s);
    std::printf("%8s %8s %6s %12s %12s %14s %10s\n", "d (mm)", "m_b (g)", "balls", "E_d (W)", "+- (W)", "ledger rel",
                "wall s");
    for (const char* d : {"2.36", "3.16", "4.76", "9.52"})
      for (const char* m : {"12.5", "25", "50"}) {
        char dur[64], warm[64];
        std::snprintf(dur, sizeof dur, "run.duration_s=%g", a.paper_duration_s);
        std::snprintf(warm, sizeof warm, "run.warmup_s=%g", 0.2 * a.paper_duration_s);
        Scene s = load_scene_file(a.scene, {std::string("balls.diameter_mm=") + d,
                                            std::string("balls.total_mass_g=") + m, dur, warm})
                      .scene;
        auto engine = make_engine(EngineKind::soft, s);
        RunOutcome r = run_engine(*engine, s, RunOptions{}, nullptr);
        std::printf("%8s %8s %6d %12.4g %12.2g %14.2e %10.1f\n", d, m, s.balls.count, r.summary.number("E_d_W"),
                    r.summary.number("E_d_stderr_W"), r.summary.number("ledger_residual_rel"),
                    r.summary.number("wall_time_s"));
        std::fflush(stdout);
      }
  }
  return 0;
}

}  // namespace millsim

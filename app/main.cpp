// millsim command line: `millsim run` (one scene, one engine), `millsim compare` (a study),
// `millsim tradeoff` (speed against accuracy on one scene) and `millsim bench`.
#include "app/bench.hpp"
#include "app/inspect.hpp"
#include "compare/command.hpp"
#include "compare/plots.hpp"
#include "compare/tradeoff.hpp"
#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "core/scene_loader.hpp"
#include "io/run_file.hpp"
#include "run/session.hpp"
#include "millsim/version.hpp"

#include <CLI/CLI.hpp>
#include <unistd.h>

#include <atomic>
#include <csignal>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

namespace {

// SIGINT / SIGTERM during `millsim run`: the handler only records the signal; the run driver
// stops at its next sample point and the summary is written as usual.
std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_stop_signal(int sig) {
  g_signal = sig;
  g_stop.store(true);
}
void install_stop_handlers() {
  struct sigaction sa{};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

std::string default_output(const std::string& scene_path, const std::string& engine) {
  return "out/" + std::filesystem::path(scene_path).stem().string() + "_" + engine + ".h5";
}

struct RunArgs {
  std::string scene, engine = "soft", output, resume;
  bool engine_given = false;
  CLI::Option* engine_opt = nullptr;  ///< the --engine flag, to tell a given engine from the default
  std::optional<double> duration, warmup, frames_every, checkpoint_every;
  std::optional<std::uint64_t> seed;
  std::vector<std::string> sets;
  bool json = false, quiet = false, list_scenes = false;
  int compress = 0;
  unsigned threads = 1;
};

/// The --set lines of the command line: --set, then --duration/--warmup, then --seed.
std::vector<std::string> command_line_overrides(const RunArgs& a) {
  std::vector<std::string> overrides = a.sets;
  for (auto& w : millsim::window_overrides(a.duration, a.warmup)) overrides.push_back(w);
  if (a.seed) overrides.push_back("run.seed=" + std::to_string(*a.seed));
  return overrides;
}

/// The first line where two scene texts differ, for the refusal of a resume with another scene.
std::string first_difference(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  for (std::string la, lb;;) {
    const bool more_a = static_cast<bool>(std::getline(sa, la)), more_b = static_cast<bool>(std::getline(sb, lb));
    if (!more_a && !more_b) break;
    if (!more_a) la.clear();
    if (!more_b) lb.clear();
    if (la != lb) return "checkpoint '" + la + "', now '" + lb + "'";
  }
  return "(no line differs)";
}

/// `millsim run --resume FILE.h5`: the checkpoint next to FILE.h5, its scene rebuilt, checked
/// against any scene and flags the command line also gives. Exits through exceptions with reasons.
struct ResumeSetup {
  millsim::RunCheckpoint checkpoint;
  millsim::Scene scene;
};
ResumeSetup prepare_resume(const RunArgs& a) {
  using namespace millsim;
  ResumeSetup r{checkpoint_to_resume(a.resume), {}};
  const RunCheckpoint& c = r.checkpoint;
  const std::string ckpt = checkpoint_path_for(a.resume);
  if (c.scene_source_toml.empty()) throw std::runtime_error(ckpt + ": holds no scene source to rebuild the scene from");
  r.scene = load_scene_string(c.scene_source_toml, c.scene_source_name, c.scene_overrides).scene;
  if (scene_to_toml(r.scene) != c.identity.scene_toml)
    throw std::runtime_error(ckpt + ": its scene source no longer gives its scene (damaged file)");
  if (!a.scene.empty()) {  // a scene on the command line too: it must be the checkpoint's
    const Scene given = load_scene_file(a.scene, command_line_overrides(a)).scene;
    if (scene_to_toml(given) != c.identity.scene_toml)
      throw std::runtime_error("--resume " + a.resume + ": the scene " + a.scene + " (with its --set, --duration, --warmup, "
                               "--seed) is not the scene of the checkpoint: " +
                               first_difference(c.identity.scene_toml, scene_to_toml(given)) +
                               "; resume without a scene file to continue the run as it was");
  } else if (!a.sets.empty() || a.duration || a.warmup || a.seed) {
    throw std::runtime_error("--resume continues the run with its own scene; --set, --duration, --warmup and --seed "
                             "need the scene file as well, and must give the same scene");
  }
  if (a.engine_given && engine_name(parse_engine_kind(a.engine)) != c.identity.engine)
    throw std::runtime_error("--resume " + a.resume + ": the run used engine " + c.identity.engine + ", not " + a.engine);
  if (a.frames_every && *a.frames_every != c.frames_every_s)
    throw std::runtime_error("--resume " + a.resume + ": the run stores frames every " + std::to_string(c.frames_every_s) +
                             " s; a resumed run keeps that interval");
  if (!a.output.empty() && std::filesystem::path(a.output) != std::filesystem::path(a.resume))
    throw std::runtime_error("--resume continues " + a.resume + " in place; -o cannot name another file");
  return r;
}

/// The progress line on stderr: rewritten in place, ended by the run's last report.
void print_progress(const millsim::Progress& p) {
  const double rate = p.wall_s > 0 ? p.t_s / p.wall_s : 0;
  const double eta = rate > 0 ? (p.t_end_s - p.t_s) / rate : 0;
  std::fprintf(stderr, "\r  t = %.4f s of %.4f s (%5.1f %%)  %.3g sim-s per wall-s  ETA %.0f s   %s", p.t_s, p.t_end_s,
               100.0 * p.t_s / p.t_end_s, rate, eta, p.final ? "\n" : "");
  std::fflush(stderr);
}

/// Warnings before a run that will be long or write a huge file, each one line.
std::vector<std::string> cost_warnings(millsim::EngineKind kind, const millsim::Engine& engine, const millsim::Scene& scene,
                                       double t_from, double frames_every_s) {
  using namespace millsim;
  std::vector<std::string> w;
  const CostEstimate c = estimate_cost(kind, engine, scene, t_from, frames_every_s);
  if (c.wall_s > 60)
    w.push_back("this run is estimated to take about " + rough_duration(c.wall_s) + " of wall time (" + c.how +
                "); Ctrl-C stops it with a summary and a checkpoint");
  if (c.frame_bytes > 1e9) {
    char b[160];
    std::snprintf(b, sizeof b, "--frames-every %g stores %.3g frames, about %.3g GB in the run file", frames_every_s, c.frames,
                  c.frame_bytes / 1e9);
    w.push_back(b);
  }
  return w;
}

/// A run needs room for its impact table: the session refuses to start below this. The size a
/// run reaches is not known before it runs, so this is a floor (a few million impacts); a disk
/// that fills later fails at the next flush, with the impacts up to the last flush and the last
/// checkpoint kept.
constexpr std::uintmax_t kMinFreeBytes = 64ull << 20;

/// What `millsim run` runs: the scene from its file and flags, or from the checkpoint it resumes.
struct RunInput {
  std::optional<ResumeSetup> resume;
  millsim::Scene scene;
  std::vector<std::string> overrides;
  std::string source_text;
};

RunInput read_run_input(const RunArgs& a) {
  using namespace millsim;
  RunInput in;
  if (!a.resume.empty()) {
    in.resume = prepare_resume(a);
    in.scene = in.resume->scene;
    return in;
  }
  if (a.scene.empty()) throw ConfigError("millsim run: give a scene file, or --resume FILE.h5");
  in.overrides = command_line_overrides(a);
  in.source_text = read_scene_text(a.scene);
  LoadedScene loaded = load_scene_string(in.source_text, a.scene, in.overrides);
  if (!a.quiet)
    for (const auto& w : loaded.warnings) std::cerr << "warning: " << w << "\n";
  in.scene = loaded.scene;
  return in;
}

/// The engine for the run, its threads set, with the warnings a user should see before it starts
/// (a scene the engine cannot model is an input error, exit 2, found before any file is made).
std::unique_ptr<millsim::Engine> engine_for_run(const RunArgs& a, millsim::EngineKind kind, const RunInput& in) {
  using namespace millsim;
  try {
    const auto warnings = validate_scene(kind, in.scene);
    if (!in.resume && !a.quiet)
      for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
  auto engine = make_engine(kind, in.scene);  // validates placement before the file is created
  try {
    engine->set_threads(a.threads);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("--threads: ") + e.what());
  }
  if (const unsigned cores = std::thread::hardware_concurrency(); !a.quiet && cores > 0 && a.threads > cores)
    std::cerr << "warning: --threads " << a.threads << " is more than the " << cores
              << " cores here: the threads take turns on them, and the run is slower than on " << cores << "\n";
  // A soft step of fewer balls than this is a few microseconds of work, and the threads hand
  // over three times per step (~1 us each between these cores; docs/performance.md, "Threads").
  constexpr std::size_t kThreadsPayFromBalls = 2000;
  if (const std::size_t balls = engine->balls().position.size();
      !a.quiet && a.threads > 1 && kind == EngineKind::soft && balls < kThreadsPayFromBalls)
    std::cerr << "warning: --threads " << a.threads << " with " << balls << " balls: a step of so few balls is shorter than the "
              << "threads' hand-overs, and the run is likely slower than with one thread (0.45x at 924 balls on 2 cores, "
              << "docs/performance.md); threads pay from a few thousand balls\n";
  if (!a.quiet)
    for (const auto& w : cost_warnings(kind, *engine, in.scene, in.resume ? in.resume->checkpoint.time_s : 0.0,
                                       in.resume ? in.resume->checkpoint.frames_every_s : a.frames_every.value_or(0.0)))
      std::cerr << "warning: " << w << "\n";
  return engine;
}

/// The run's options: progress, frames, checkpoints, and the scene's source for the file (a
/// resumed run keeps its own).
millsim::RunOptions run_options(const RunArgs& a, const RunInput& in) {
  using namespace millsim;
  RunOptions opts;
  if (!a.quiet && isatty(STDERR_FILENO)) opts.progress = print_progress;
  opts.frames_every_s = a.frames_every.value_or(0.0);  // a resumed run keeps its own (the session sets it)
  opts.checkpoint_every_s = a.checkpoint_every ? *a.checkpoint_every : in.resume ? in.resume->checkpoint.checkpoint_every_s : 0.0;
  if (in.resume) {
    opts.scene_source_name = in.resume->checkpoint.scene_source_name;
    opts.scene_source_toml = in.resume->checkpoint.scene_source_toml;
    opts.scene_overrides = in.resume->checkpoint.scene_overrides;
  } else {
    opts.scene_source_name = a.scene;
    opts.scene_source_toml = in.source_text;
    opts.scene_overrides = in.overrides;
  }
  opts.stop = &g_stop;
  return opts;
}

/// What `millsim run` prints when the run ends or is stopped, and its exit code.
int report_run(const RunArgs& a, const RunInput& in, const millsim::RunOutcome& r, const millsim::Session& session,
               const std::string& out, const char* engine_name) {
  using namespace millsim;
  if (!session.xdmf_path().empty() && !a.quiet && !a.json)
    std::cerr << session.frames_written() << " frames; open " << session.xdmf_path() << " in ParaView\n";
  if (r.interrupted) {
    const int sig = g_signal;
    std::cerr << "millsim: stopped by " << (sig == SIGTERM ? "SIGTERM" : "SIGINT") << " at t = " << r.summary.simulated_s
              << " s of " << in.scene.run.duration_s << " s. " << out
              << " holds every impact so far and the summary over the window simulated (summary/interrupted_at_s); "
              << "the state is saved in " << session.checkpoint_path() << ". To finish the run: millsim run --resume " << out << "\n";
    if (a.json) std::cout << summary_json(r.summary) << "\n";
    return 128 + (sig ? sig : SIGINT);
  }
  if (a.json) {
    std::cout << summary_json(r.summary) << "\n";
  } else if (!a.quiet) {
    std::cout << "Run summary (" << (a.scene.empty() ? in.resume->checkpoint.scene_source_name : a.scene) << ", engine "
              << engine_name << ")\n"
              << readable_summary(r.summary) << "Impact log and summary written to " << out << "\n";
  }
  return 0;
}

int cmd_run(const RunArgs& a) {
  using namespace millsim;
  if (a.list_scenes) return list_scenes();
  const RunInput in = read_run_input(a);
  const EngineKind kind = parse_engine_kind(in.resume ? in.resume->checkpoint.identity.engine : a.engine);
  const std::string out = in.resume ? a.resume : a.output.empty() ? default_output(a.scene, engine_name(kind)) : a.output;
  if (auto dir = std::filesystem::path(out).parent_path(); !dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw std::runtime_error(out + ": cannot create the output folder " + dir.string() + ": " + ec.message());
  }
  auto engine = engine_for_run(a, kind, in);
  Session session(*engine, in.scene, out, in.resume ? &in.resume->checkpoint : nullptr,
                  SessionOptions{kMinFreeBytes, a.compress, std::nullopt});
  const RunOptions opts = run_options(a, in);
  if (!a.quiet && !a.json) {
    std::cerr << "millsim " << kVersion << ": " << in.scene.balls.count << " balls, engine " << engine->name() << ", "
              << in.scene.run.duration_s << " s simulated (window from " << in.scene.run.warmup_s << " s) -> " << out;
    if (in.resume) std::cerr << ", resumed at t = " << in.resume->checkpoint.time_s << " s";
    if (opts.checkpoint_every_s > 0) std::cerr << ", checkpoint every " << opts.checkpoint_every_s << " s";
    std::cerr << "\n";
  }
  install_stop_handlers();
  const RunOutcome r = session.run(opts);
  return report_run(a, in, r, session, out, engine->name());
}

/// `millsim check SCENE.toml`: the scene loaded as `millsim run` would (with the same flags).
int cmd_check(const RunArgs& a) {
  using namespace millsim;
  const LoadedScene loaded = load_scene_file(a.scene, command_line_overrides(a));
  std::vector<EngineKind> kinds{EngineKind::soft, EngineKind::event};
  if (a.engine_given) kinds = {parse_engine_kind(a.engine)};
  return print_check(loaded.scene, kinds, a.frames_every.value_or(0.0), loaded.warnings);
}

/// The flags that change the scene, the same for `run` and `check` (command_line_overrides).
void add_scene_flags(CLI::App* cmd, RunArgs& a) {
  cmd->add_option("--duration", a.duration, "end time of the run [s] (overrides run.duration_s)");
  cmd->add_option("--warmup", a.warmup, "start of the measuring window [s] (overrides run.warmup_s)");
  cmd->add_option("--seed", a.seed, "placement seed (overrides run.seed)");
  cmd->add_option("--set", a.sets, "override a config key: section.key=value (repeatable)");
}

/// A finite number of seconds, > 0 (or >= 0 with zero_ok), with a one-line message
/// (CLI::PositiveNumber prints its whole double range).
CLI::Validator seconds_check(bool zero_ok) {
  const std::string rule = zero_ok ? "S >= 0" : "S > 0";
  return CLI::Validator(
      [zero_ok, rule](std::string& s) {
        char* end = nullptr;
        const double x = std::strtod(s.c_str(), &end);
        const bool ok = end && *end == '\0' && std::isfinite(x) && (zero_ok ? x >= 0 : x > 0);
        return ok ? std::string() : "must be a number of seconds " + rule.substr(2) + " (got " + s + ")";
      },
      rule);
}
const CLI::Validator kPositiveSeconds = seconds_check(false);
const CLI::Validator kNonNegativeSeconds = seconds_check(true);

/// A loader message about the overrides the run flags turned into, in the flags' terms.
std::string in_flag_terms(std::string msg) {
  for (const auto& [set, flag] : {std::pair<std::string, std::string>{"--set run.duration_s=", "--duration "},
                                  {"--set run.warmup_s=", "--warmup "},
                                  {"--set run.seed=", "--seed "}})
    for (std::size_t at; (at = msg.find(set)) != std::string::npos;) msg.replace(at, set.size(), flag);
  return msg;
}

/// `render -o`: a folder of PNGs, a .gif, or a .mp4 (with ffmpeg); anything else is refused.
void check_render_output(const std::string& out) {
  namespace fs = std::filesystem;
  const std::string ext = fs::path(out).extension().string();
  if (ext == ".gif" || ext.empty() || fs::is_directory(out) || out.back() == '/') return;
  if (ext == ".mp4") {
    const char* path = std::getenv("PATH");
    std::string dirs = path ? path : "/usr/bin:/bin";
    for (std::size_t a = 0, b; a <= dirs.size(); a = b + 1) {
      b = dirs.find(':', a);
      if (b == std::string::npos) b = dirs.size();
      if (::access((dirs.substr(a, b - a) + "/ffmpeg").c_str(), X_OK) == 0) return;
    }
    throw millsim::ConfigError("-o " + out + ": an MP4 needs ffmpeg, which is not installed (apt-get install ffmpeg); "
                               "-o movie.gif or -o a folder/ work without it");
  }
  throw millsim::ConfigError("-o " + out + ": render writes a folder of PNG frames, a .gif or a .mp4, not a " + ext + " file");
}

/// `millsim run`: its flags into `a`.
CLI::App* add_run_command(CLI::App& app, RunArgs& a) {
  CLI::App* run = app.add_subcommand("run", "simulate one scene with one engine, write an HDF5 file");
  run->add_option("scene", a.scene, "scene file (TOML, see configs/README.md); with --resume optional")->check(CLI::ExistingFile);
  a.engine_opt = run->add_option("--engine", a.engine, "soft | event")
                     ->capture_default_str()
                     ->check(CLI::IsMember({"soft", "event", "soft_sphere", "event_driven"}));
  add_scene_flags(run, a);
  run->add_option("-o,--output", a.output, "output HDF5 file (default out/<scene>_<engine>.h5)");
  run->add_option("--frames-every", a.frames_every, "store ball and vial frames every S simulated seconds (/frames, plus an .xmf for ParaView)")
      ->check(kPositiveSeconds);
  run->add_option("--checkpoint-every", a.checkpoint_every,
                  "save the whole state every S simulated seconds into <output>.checkpoint.h5 (for --resume)")
      ->check(kPositiveSeconds);
  run->add_option("--resume", a.resume, "continue the run in FILE.h5 from its last checkpoint, bit for bit as if never stopped")
      ->check(CLI::ExistingFile);
  run->add_option("--compress", a.compress, "compress the impact table (deflate level 1-9, about 37 % smaller, slower); 0: none")
      ->check(CLI::Range(0, 9))->capture_default_str();
  run->add_option("--threads", a.threads, "threads for the soft-sphere engine (the results are the same for every count)")
      ->check(CLI::Range(1u, 256u))->capture_default_str();
  run->add_flag("--json", a.json, "print the summary as one JSON object on stdout");
  run->add_flag("--quiet", a.quiet, "no progress line or readable summary");
  run->add_flag("--list-scenes", a.list_scenes, "list the shipped scenes and studies, and exit");
  return run;
}

/// `millsim info FILE`.
CLI::App* add_info_command(CLI::App& app, std::string& file) {
  CLI::App* info = app.add_subcommand("info", "what a run file holds: E_d with its error, its parts, the ledger, the settings");
  info->add_option("file", file, "run file (HDF5) written by millsim run")->required()->check(CLI::ExistingFile);
  return info;
}

/// `millsim check SCENE`: its flags into `a`.
CLI::App* add_check_command(CLI::App& app, RunArgs& a) {
  CLI::App* check = app.add_subcommand("check", "validate a scene, print it resolved, and estimate each engine's cost");
  check->add_option("scene", a.scene, "scene file (TOML, see configs/README.md)")->required()->check(CLI::ExistingFile);
  a.engine_opt = check->add_option("--engine", a.engine, "soft | event (default: both)")
                     ->check(CLI::IsMember({"soft", "event", "soft_sphere", "event_driven"}));
  add_scene_flags(check, a);
  check->add_option("--frames-every", a.frames_every, "frames every S simulated seconds (for the file size)")
      ->check(kPositiveSeconds);
  return check;
}

/// `millsim compare STUDY`: its flags into `a`.
CLI::App* add_compare_command(CLI::App& app, millsim::compare::CompareCommand& a) {
  CLI::App* compare = app.add_subcommand("compare", "run a study over ball sizes x loads with both engines, fit and report");
  compare->add_option("study", a.study, "study file (TOML, see configs/README.md)")->required()->check(CLI::ExistingFile);
  compare->add_option("-o,--output", a.output, "output folder (default out/<study name>)");
  compare->add_option("--jobs", a.jobs, "cells run at once (default: the number of cores)");
  compare->add_flag("--quick", a.quick, "apply the study's [study.quick] settings (a few minutes on 2 cores)");
  compare->add_option("--engines", a.engines, "comma-separated engines, replacing the study's (soft,event)");
  compare->add_option("--shard", a.shard, "run only shard K of N (K/N), for job-array schedulers");
  compare->add_option("--merge", a.merge, "build the report from the finished cells in these folders")->expected(1, -1);
  compare->add_flag("--keep-impacts", a.keep_impacts,
                    "store every cell's impact table in its run file (default: summaries, spectra and series only)");
  compare->add_flag("--no-plots", a.no_plots, "skip the figures");
  compare->add_flag("--quiet", a.quiet, "no progress lines");
  return compare;
}

/// `millsim tradeoff SCENE`: its flags into `a`.
CLI::App* add_tradeoff_command(CLI::App& app, millsim::compare::TradeoffCommand& a) {
  CLI::App* tradeoff = app.add_subcommand("tradeoff", "measure speed against accuracy of each engine's numerical settings on one scene");
  tradeoff->add_option("scene", a.scene, "scene file (TOML, see configs/README.md)")->required()->check(CLI::ExistingFile);
  tradeoff->add_option("-o,--output", a.output, "output folder (default out/tradeoff_<scene>)");
  tradeoff->add_option("--reference", a.reference, "reference setting, ENGINE:key=value,... (soft: n, k_scale; event: tc, tol)")->capture_default_str();
  tradeoff->add_option("--settings", a.settings, "settings to measure instead of the default ladder (same form as --reference)")->expected(1, -1);
  tradeoff->add_option("--duration", a.duration, "end time of every run [s] (overrides run.duration_s)");
  tradeoff->add_option("--warmup", a.warmup, "start of the measuring window [s] (overrides run.warmup_s)");
  tradeoff->add_option("--set", a.sets, "override a scene key for every run: section.key=value (repeatable)");
  tradeoff->add_option("--budget", a.budget_s, "wall-time limit per setting [s]; a run beyond it is reported as failed")->capture_default_str();
  tradeoff->add_flag("--no-plots", a.no_plots, "skip the Pareto figure");
  tradeoff->add_flag("--quiet", a.quiet, "no progress lines");
  return tradeoff;
}

struct RenderArgs {
  std::vector<std::string> runs;
  std::string output = "out/movie.gif", color = "speed", heatmap, frame = "lab";
  std::optional<double> from, to;
};

/// `millsim render RUN...`: its flags into `a`.
CLI::App* add_render_command(CLI::App& app, RenderArgs& a) {
  CLI::App* render = app.add_subcommand("render", "draw a run's frames: PNG frames or an animated GIF, and a heat map of wall impacts");
  render->add_option("runs", a.runs, "HDF5 files of runs with frames (several: drawn side by side)")->required()->check(CLI::ExistingFile);
  render->add_option("-o,--output", a.output, "movie.gif, or a folder for PNG frames")->capture_default_str();
  render->add_option("--from", a.from, "first frame time [s]");
  render->add_option("--to", a.to, "last frame time [s]");
  render->add_option("--color", a.color, "colour balls by speed or by impact_energy (dissipated since the last frame)")
      ->check(CLI::IsMember({"speed", "impact_energy"}))->capture_default_str();
  render->add_option("--heatmap", a.heatmap, "heat map PNG (default: next to the output, *_heatmap.png)");
  render->add_option("--frame", a.frame, "lab (the vial moving) or vial (the balls seen from the vial, which stands still)")
      ->check(CLI::IsMember({"lab", "vial"}))->capture_default_str();
  return render;
}

/// `millsim render`: scripts/render.py on the runs' frames.
int cmd_render(const RenderArgs& a) {
  check_render_output(a.output);
  std::vector<std::string> args = a.runs;
  auto num = [](double x) { return std::to_string(x); };
  args.insert(args.end(), {"-o", a.output, "--color", a.color, "--frame", a.frame});
  if (a.from) args.insert(args.end(), {"--from", num(*a.from)});
  if (a.to) args.insert(args.end(), {"--to", num(*a.to)});
  if (!a.heatmap.empty()) args.insert(args.end(), {"--heatmap", a.heatmap});
  if (auto dir = std::filesystem::path(a.output).parent_path(); !dir.empty()) std::filesystem::create_directories(dir);
  const int rc = millsim::compare::run_python_script("render.py", args);
  if (rc != 0) std::cerr << "error: scripts/render.py failed (exit " << rc << ")\n";
  return rc == 0 ? 0 : 1;
}

/// `millsim bench`: its flags into `a`.
CLI::App* add_bench_command(CLI::App& app, millsim::BenchArgs& a) {
  CLI::App* bench = app.add_subcommand("bench", "benchmark the engines on fixed scenes (prints figures)");
  bench->add_option("--scene", a.scene, "SPEX scene the benchmark cells are derived from (the planetary and mixer cells: planetary_pm100.toml and mixer_mm400.toml beside it)")->capture_default_str();
  bench->add_option("--engine", a.engines, "soft | event | both")->capture_default_str();
  bench->add_option("--simulate", a.simulate_s, "simulated seconds per measurement after warm-up")
      ->check(kPositiveSeconds)->capture_default_str();
  bench->add_option("--warmup", a.warmup_s, "simulated warm-up seconds before timing (default: each scene's run.warmup_s)")
      ->check(kNonNegativeSeconds);
  bench->add_option("--repeats", a.repeats, "timed windows per cell (best and median reported)")->capture_default_str()->check(CLI::PositiveNumber);
  bench->add_flag("--paper-cells", a.paper_cells, "also run the 12 paper cells and report E_d and the ledger");
  bench->add_flag("--scaling", a.scaling, "also measure cost and peak memory against N = 10, 100, 1000, 5000 balls");
  bench->add_option("--paper-duration", a.paper_duration_s, "simulated seconds per paper cell")
      ->check(kPositiveSeconds)->capture_default_str();
  bench->add_option("--threads", a.threads, "soft-sphere thread counts, comma-separated (e.g. 1,2: the speed-up of 2)")
      ->delimiter(',')->check(CLI::Range(1u, 256u))->capture_default_str();
  return bench;
}

}  // namespace

int main(int argc, char** argv) {
  millsim::disable_hdf5_exit_teardown();
  CLI::App app{"millsim: DEM simulation of high-energy ball mills (SPEX 8000)"};
  app.set_version_flag("--version", std::string(millsim::kVersion));
  app.require_subcommand(1);
  RunArgs ra, ca_check;
  std::string info_file;
  millsim::compare::CompareCommand ca;
  millsim::compare::TradeoffCommand ta;
  RenderArgs rna;
  millsim::BenchArgs ba;
  CLI::App* run = add_run_command(app, ra);
  CLI::App* info = add_info_command(app, info_file);
  CLI::App* check = add_check_command(app, ca_check);
  CLI::App* compare = add_compare_command(app, ca);
  CLI::App* tradeoff = add_tradeoff_command(app, ta);
  CLI::App* render = add_render_command(app, rna);
  CLI::App* bench = add_bench_command(app, ba);

  // One convention for every usage or input error: one line naming the flag or the file, exit 2
  // (a run that fails exits 1). CLI11's own errors are mapped to it; --help and --version exit 0.
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) known = known || sub->get_name() == argv[1];
    if (!known) {
      std::cerr << "error: unknown command '" << argv[1] << "': use run, check, info, compare, tradeoff, render or bench (see millsim --help)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "error: " << e.what() << " (see millsim --help)\n";
    return 2;
  }
  try {
    ra.engine_given = ra.engine_opt->count() > 0;
    if (*run) return cmd_run(ra);
    if (*info) return millsim::cmd_info(info_file);
    if (*check) {
      ca_check.engine_given = ca_check.engine_opt->count() > 0;
      return cmd_check(ca_check);
    }
    if (*bench) return millsim::run_bench(ba);
    if (*compare) return millsim::compare::run_compare(ca);
    if (*tradeoff) return millsim::compare::run_tradeoff(ta);
    if (*render) return cmd_render(rna);
  } catch (const millsim::ConfigError& e) {
    std::cerr << "error: " << in_flag_terms(e.what()) << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

#include "run/driver.hpp"

#include "run/ball_columns.hpp"
#include "run/frames_observer.hpp"
#include "run/guards.hpp"
#include "run/run_description.hpp"
#include "run/run_file_observer.hpp"
#include "run/series_observer.hpp"
#include "run/tally_observer.hpp"
#include "millsim/version.hpp"

#include <chrono>
#include <stdexcept>

namespace millsim {

namespace {

/// How often a run with a stop flag looks at it [simulated s].
constexpr double kStopPoll_s = 0.01;

/// A clock of the driver: due at multiples k * every_s (k counts up from 1).
struct Clock {
  double every_s = 0;
  long k = 1;
  double next() const { return every_s > 0 ? static_cast<double>(k) * every_s : INFINITY; }
};

/// Fans the engine's impact batches out to the observers.
struct ObserverSink final : ImpactSink {
  std::vector<Observer*>& all;
  explicit ObserverSink(std::vector<Observer*>& a) : all(a) {}
  void consume(std::span<const Impact> impacts) override {
    for (Observer* o : all) o->on_impacts(impacts);
  }
};

class Driver {
 public:
  Driver(Engine& engine, const Scene& scene, const RunOptions& opts, H5RunWriter* writer)
      : opts_(opts), ctx_{engine, scene, {}, false, 0}, writer_(writer), sink_(all_) {
    series_.every_s = opts.series_interval_s > 0 ? opts.series_interval_s : scene.run.duration_s / 1000.0;
    checkpoint_.every_s = opts.checkpoint_path.empty() ? 0.0 : opts.checkpoint_every_s;
    own_.push_back(std::make_unique<RunDescription>());
    own_.push_back(std::make_unique<TallyObserver>(scene, engine));
    own_.push_back(std::make_unique<SeriesObserver>());
    if (writer && opts.frames_every_s > 0) own_.push_back(std::make_unique<FramesObserver>(*writer, scene, opts.frames_every_s));
    own_.push_back(std::make_unique<LedgerGuard>());
    if (opts.max_wall_s > 0) own_.push_back(std::make_unique<WallBudgetGuard>(opts.max_wall_s));
    if (opts.progress) own_.push_back(std::make_unique<ProgressObserver>(opts.progress));
    for (auto& o : own_) all_.push_back(o.get());
    for (Observer* o : opts.extra_observers) all_.push_back(o);
    if (writer) {
      own_.push_back(std::make_unique<RunFileObserver>(*writer));
      all_.push_back(own_.back().get());
    }
    for (Observer* o : all_)
      if (o->interval_s() > 0) ticks_.push_back({o, Clock{o->interval_s()}});
  }
  RunOutcome run();

 private:
  void begin();
  bool pass();  ///< one target of the clock; false once the run is stopped
  void sample();
  void save_checkpoint();
  void load_checkpoint(const RunCheckpoint& c);
  double wall_s() const { return wall_before_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

  const RunOptions& opts_;
  RunContext ctx_;
  H5RunWriter* writer_;
  Observers own_;
  std::vector<Observer*> all_;
  ObserverSink sink_;
  std::vector<std::pair<Observer*, Clock>> ticks_;
  Clock series_, checkpoint_;
  RunOutcome out_;
  double wall_before_ = 0;  // wall time of the run before the checkpoint it resumed from
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

void Driver::sample() {
  const EnergyLedger l = ctx_.engine.ledger();
  for (Observer* o : all_) o->on_sample(ctx_, l);
}

void Driver::begin() {
  if (opts_.resume) {
    load_checkpoint(*opts_.resume);
  } else {
    ctx_.ledger_start = ctx_.engine.ledger();
    for (Observer* o : all_) o->on_start(ctx_);
  }
  if (writer_) writer_->begin_streaming();  // from here on the file only grows (SWMR, crash-safe)
}

bool Driver::pass() {
  Engine& engine = ctx_.engine;
  const double t_end = ctx_.scene.run.duration_s;
  // With a stop flag, look at it at least every kStopPoll_s of simulated time.
  const double t_poll = opts_.stop ? engine.time() + kStopPoll_s : INFINITY;
  double target = std::fmin(std::fmin(t_end, series_.next()), std::fmin(checkpoint_.next(), t_poll));
  for (const auto& [o, clock] : ticks_) target = std::fmin(target, clock.next());
  const bool series_due = std::fmin(t_end, series_.next()) <= target, checkpoint_due = checkpoint_.next() <= target;
  series_.k += series_due;
  checkpoint_.k += checkpoint_due;
  // Reaching a target is one more advance_to, which changes neither engine's trajectory. If the
  // last step overshot, the state is already the first one at or past the target, exactly what
  // advance_to(target) would give: what is due is taken from it, never dropped.
  const bool overshot = target <= engine.time();
  if (!overshot) engine.advance_to(target, sink_);
  for (auto& [o, clock] : ticks_)
    if (clock.next() <= target) ++clock.k, o->on_tick(ctx_);
  if (series_due) sample();
  const bool stopping = !overshot && opts_.stop && opts_.stop->load();
  if (checkpoint_due || (stopping && !opts_.checkpoint_path.empty())) save_checkpoint();
  if (!stopping) return true;
  if (!series_due) sample();  // the series ends where the run stopped
  ctx_.interrupted = true;
  return false;
}

RunOutcome Driver::run() {
  try {
    begin();
    while (ctx_.engine.time() < ctx_.scene.run.duration_s && pass()) {
    }
  } catch (const std::exception& ex) {
    ctx_.wall_s = wall_s();
    std::string msg = ex.what();
    for (Observer* o : all_) o->on_failure(ctx_, msg);
    if (out_.checkpoints > 0 || opts_.resume)
      msg += "; the last checkpoint (t = " + std::to_string(out_.checkpoints > 0 ? out_.last_checkpoint_s : opts_.resume->time_s) +
             " s) is in " + opts_.checkpoint_path + ", for millsim run --resume once the cause is removed";
    throw std::runtime_error(msg);
  }
  ctx_.engine.flush_open_impacts(sink_);
  ctx_.wall_s = wall_s();
  out_.interrupted = ctx_.interrupted;
  out_.ledger_start = ctx_.ledger_start;
  out_.ledger_end = ctx_.engine.ledger();
  for (Observer* o : all_) o->finish(ctx_, out_);
  return std::move(out_);
}

// The checkpoint holds the driver's clocks, the ledger at t = 0 and the wall time so far, then
// every observer's state in registration order, then the engine's. It is saved only at the end
// of a pass, when everything due at this target was done, so a resumed run takes the next
// pass exactly as this one would have.
void Driver::save_checkpoint() {
  StateWriter w;
  w.tag("run");
  w.put(series_.k);
  for (const auto& [o, clock] : ticks_) w.put(clock.k);
  w.put(checkpoint_.k);
  w.put(ctx_.ledger_start);
  w.put(wall_s());
  for (const Observer* o : all_) o->save(w);
  ctx_.engine.save_state(w);
  w.tag("end");
  RunCheckpoint c;
  c.identity = {kVersion, ctx_.engine.name(), scene_to_toml(ctx_.scene)};
  c.scene_source_name = opts_.scene_source_name;
  c.scene_source_toml = opts_.scene_source_toml;
  c.scene_overrides = opts_.scene_overrides;
  c.time_s = ctx_.engine.time();
  if (writer_) c.impacts_in_file = writer_->impacts_written(), c.frames_in_file = writer_->frames_written();
  c.frames_every_s = opts_.frames_every_s;
  c.checkpoint_every_s = opts_.checkpoint_every_s;
  c.state = w.bytes();
  write_checkpoint_file(opts_.checkpoint_path, c, ball_state_columns(ctx_.engine.balls()));
  ++out_.checkpoints;
  out_.last_checkpoint_s = ctx_.engine.time();
}

void Driver::load_checkpoint(const RunCheckpoint& c) {
  StateReader r(c.state);
  r.tag("run");
  r.get(series_.k);
  for (auto& [o, clock] : ticks_) r.get(clock.k);
  r.get(checkpoint_.k);
  r.get(ctx_.ledger_start);
  r.get(wall_before_);
  for (Observer* o : all_) o->load(r);
  ctx_.engine.load_state(r);
  r.tag("end");
  if (!r.at_end()) throw std::runtime_error("checkpoint state: bytes left over after the end (damaged file)");
  // The resumed run may checkpoint at another interval: the next one is the first multiple of
  // it after now (checkpoints change nothing in the trajectory).
  if (checkpoint_.every_s > 0) checkpoint_.k = static_cast<long>(std::floor(ctx_.engine.time() / checkpoint_.every_s)) + 1;
}

}  // namespace

RunOutcome run_engine(Engine& engine, const Scene& scene, const RunOptions& opts, H5RunWriter* writer) {
  return Driver(engine, scene, opts, writer).run();
}

}  // namespace millsim

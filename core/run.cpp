#include "core/run.hpp"

#include "core/json.hpp"
#include "millsim/version.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <iomanip>

namespace millsim {

double ledger_residual_J(const EnergyLedger& a, const EnergyLedger& b) {
  const double w = b.wall_work_J - a.wall_work_J;
  const double dmech = b.mechanical_J() - a.mechanical_J();
  const double diss = b.dissipated_J - a.dissipated_J;
  const double dstored = b.stored_J - a.stored_J;
  return std::fabs(w - dmech - diss - dstored);
}

double ledger_residual_rel(const EnergyLedger& a, const EnergyLedger& b) {
  const double scale = std::fmax(std::fabs(b.wall_work_J - a.wall_work_J),
                                 std::fabs(b.dissipated_J - a.dissipated_J + b.stored_J - a.stored_J));
  return scale > 0 ? ledger_residual_J(a, b) / scale : 0.0;
}

namespace {

struct TeeSink final : ImpactSink {
  Tallies& tallies;
  H5RunWriter* writer;
  TeeSink(Tallies& t, H5RunWriter* w) : tallies(t), writer(w) {}
  void consume(std::span<const Impact> impacts) override {
    tallies.consume(impacts);
    if (writer) writer->consume(impacts);
  }
};

void print_progress(double t, double t_end, double wall, bool final) {
  const double rate = wall > 0 ? t / wall : 0;
  const double eta = rate > 0 ? (t_end - t) / rate : 0;
  std::fprintf(stderr, "\r  t = %.4f s of %.4f s (%5.1f %%)  %.3g sim-s per wall-s  ETA %.0f s   %s", t, t_end,
               100.0 * t / t_end, rate, eta, final ? "\n" : "");
  std::fflush(stderr);
}

/// The balls' state as columns (lab frame, SI), for the failure report in the HDF5 file.
Columns ball_state_columns(const BallsView& b) {
  Columns c;
  const char* names[3][3] = {{"x_m", "y_m", "z_m"}, {"vx_m_s", "vy_m_s", "vz_m_s"}, {"wx_rad_s", "wy_rad_s", "wz_rad_s"}};
  const std::span<const Vec3> src[3] = {b.position, b.velocity, b.spin};
  for (int q = 0; q < 3; ++q)
    for (int k = 0; k < 3; ++k) {
      std::vector<double> col(src[q].size());
      for (std::size_t i = 0; i < col.size(); ++i) col[i] = src[q][i][k];
      c.columns.emplace_back(names[q][k], std::move(col));
    }
  return c;
}

/// How often a run with a stop flag looks at it [simulated s].
constexpr double kStopPoll_s = 0.01;

/// Ledger guard: a residual beyond this share of the energy turned over is a blow-up, not
/// integration error (the soft engine's is ~1e-3 at n = 40, the event engine's ~1e-15).
constexpr double kLedgerGuard = 0.5;

void check_ledger(const Engine& engine, const EnergyLedger& a, const EnergyLedger& b) {
  const double scale = std::fmax(std::fmax(std::fabs(b.wall_work_J - a.wall_work_J),
                                           std::fabs(b.dissipated_J - a.dissipated_J + b.stored_J - a.stored_J)),
                                 std::fmax(a.kinetic_J + a.rotational_J, b.kinetic_J + b.rotational_J));
  const double res = ledger_residual_J(a, b);
  if (!(res <= kLedgerGuard * scale)) {  // also catches NaN
    const BallsView v = engine.balls();
    std::size_t fastest = 0;
    for (std::size_t i = 1; i < v.velocity.size(); ++i)
      if (!(v.velocity[i].squaredNorm() <= v.velocity[fastest].squaredNorm())) fastest = i;
    std::ostringstream o;
    o << engine.name() << " engine: the energy ledger does not close at t = " << engine.time() << " s (residual "
      << res << " J against " << scale << " J turned over); the fastest ball is " << fastest << " at "
      << (v.velocity.empty() ? 0.0 : v.velocity[fastest].norm()) << " m/s; the likely cause is "
      << (std::string(engine.name()) == "soft" ? "a time step too large for this stiffness (soft_sphere.steps_per_contact)"
                                               : "missed or corrected wall contacts (event_driven.root_tolerance)");
    throw std::runtime_error(o.str());
  }
}

}  // namespace

RunOutcome run_engine(Engine& engine, const Scene& scene, const RunOptions& opts, H5RunWriter* writer) {
  using clock = std::chrono::steady_clock;
  const double t_end = scene.run.duration_s, t_warm = scene.run.warmup_s;
  RunOutcome out;
  // Error blocks of whole motion periods (the translation's base frequency, or the precession).
  const double f_motion = scene.frequency_hz > 0 && !scene.translation.empty()
                              ? scene.frequency_hz
                              : std::fabs(scene.precession.rate_rad_s) / (2 * M_PI);
  out.tallies = std::make_unique<Tallies>(t_warm, t_end, engine.short_contact_s(), f_motion > 0 ? 1 / f_motion : 0.0);
  TeeSink sink(*out.tallies, writer);
  const double dt_series = opts.series_interval_s > 0 ? opts.series_interval_s : t_end / 1000.0;

  std::vector<double> ts, kin, rot, pot, diss, work, stored;
  auto sample = [&] {
    const EnergyLedger l = engine.ledger();
    ts.push_back(engine.time());
    kin.push_back(l.kinetic_J);
    rot.push_back(l.rotational_J);
    pot.push_back(l.potential_J);
    diss.push_back(l.dissipated_J);
    work.push_back(l.wall_work_J);
    stored.push_back(l.stored_J);
    return l;
  };
  // Frames (issue 7): the state at fixed simulated-time intervals. Reaching a frame time is one
  // more advance_to, which changes nothing in either engine's trajectory.
  const VialMotion motion(scene);
  const double dt_frames = writer ? opts.frames_every_s : 0.0;
  auto frame = [&] {
    const BallsView b = engine.balls();
    writer->write_frame(engine.time(), b.position, b.velocity, b.spin, 2 * scene.balls.radius_m, motion.at(engine.time()),
                        scene.vial.radius_m, scene.vial.length_m);
  };
  // Checkpoints (issue 6): the driver's own state (loop counters, series, ledger at t = 0,
  // tallies), then the engine's. Saved only at the end of a loop pass, when every action due
  // at this target has been taken, so a resumed run takes the next pass exactly as this one.
  long k = 1, kf = 1, kc = 1;
  double wall_before = 0;  // wall time of the run before the checkpoint it resumed from
  const double dt_ckpt = opts.checkpoint_path.empty() ? 0.0 : opts.checkpoint_every_s;
  std::vector<double>* series_columns[] = {&ts, &kin, &rot, &pot, &diss, &work, &stored};
  const auto start = clock::now();
  auto save_checkpoint = [&] {
    StateWriter w;
    w.tag("run");
    for (long x : {k, kf, kc}) w.put(x);
    for (const auto* col : series_columns) w.put(*col);
    w.put(out.ledger_start);
    w.put(wall_before + std::chrono::duration<double>(clock::now() - start).count());
    out.tallies->save_state(w);
    engine.save_state(w);
    // The impacts not yet in a whole chunk stay in the checkpoint, not the file: flushing a
    // partial chunk at every checkpoint would rewrite it, and SWMR mode never reuses the space.
    w.tag("writer");
    w.put(writer ? writer->buffered() : std::vector<Impact>{});
    w.tag("end");
    RunCheckpoint c;
    c.version = kVersion;
    c.engine = engine.name();
    c.scene_toml = scene_to_toml(scene);
    c.scene_source_name = opts.scene_source_name;
    c.scene_source_toml = opts.scene_source_toml;
    c.scene_overrides = opts.scene_overrides;
    c.time_s = engine.time();
    if (writer) {
      c.impacts_in_file = writer->impacts_written();
      c.frames_in_file = writer->frames_written();
    }
    c.frames_every_s = opts.frames_every_s;
    c.checkpoint_every_s = opts.checkpoint_every_s;
    c.state = w.bytes();
    write_checkpoint_file(opts.checkpoint_path, c, ball_state_columns(engine.balls()));
    ++out.checkpoints;
    out.last_checkpoint_s = engine.time();
  };
  if (opts.resume) {
    const RunCheckpoint& c = *opts.resume;
    if (c.engine != engine.name() || c.scene_toml != scene_to_toml(scene) || c.version != kVersion)
      throw std::invalid_argument("run_engine: the checkpoint belongs to another engine, scene or version");
    StateReader r(c.state);
    r.tag("run");
    for (long* x : {&k, &kf, &kc}) r.get(*x);
    for (auto* col : series_columns) r.get(*col);
    r.get(out.ledger_start);
    r.get(wall_before);
    out.tallies->load_state(r);
    engine.load_state(r);
    r.tag("writer");
    std::vector<Impact> buffered;
    r.get(buffered);
    if (writer) writer->consume(buffered);  // back into the writer's buffer: the same chunks follow
    r.tag("end");
    if (!r.at_end()) throw std::runtime_error("checkpoint state: bytes left over after the end (damaged file)");
    // The resumed run may checkpoint at another interval: the next one is the first multiple
    // of it after now (checkpoints change nothing in the trajectory).
    if (dt_ckpt > 0) kc = static_cast<long>(std::floor(engine.time() / dt_ckpt)) + 1;
  } else {
    out.ledger_start = engine.ledger();
    sample();
    if (dt_frames > 0) frame();
  }
  if (writer) writer->begin_streaming();  // from here on the file only grows (SWMR, crash-safe)
  auto last_print = start;
  bool printed = false;
  try {
    while (engine.time() < t_end) {
      const double t_series = std::fmin(t_end, static_cast<double>(k) * dt_series);
      const double t_frame = dt_frames > 0 ? static_cast<double>(kf) * dt_frames : INFINITY;
      const double t_ckpt = dt_ckpt > 0 ? static_cast<double>(kc) * dt_ckpt : INFINITY;
      // With a stop flag, look at it at least every kStopPoll_s of simulated time.
      const double t_poll = opts.stop ? engine.time() + kStopPoll_s : INFINITY;
      const double target = std::fmin(std::fmin(t_series, t_frame), std::fmin(t_ckpt, t_poll));
      const bool series_due = t_series <= target, frame_due = t_frame <= target, ckpt_due = t_ckpt <= target;
      k += series_due;
      kf += frame_due;
      kc += ckpt_due;
      if (target <= engine.time()) {
        // The last step overshot: the state is already the first one at or past the target,
        // exactly what advance_to(target) would give. Samples, frames and checkpoints due are
        // taken from it, never dropped, so extra targets (polls, checkpoints) change nothing.
        if (frame_due) frame();
        if (series_due) check_ledger(engine, out.ledger_start, sample());
        if (ckpt_due) save_checkpoint();
        continue;
      }
      // Reaching a target is one more advance_to, which changes neither engine's trajectory:
      // frames, polls and checkpoints leave the impact log as it is.
      engine.advance_to(target, sink);
      if (frame_due) frame();
      if (series_due) {
        check_ledger(engine, out.ledger_start, sample());
        const auto now = clock::now();
        if (opts.max_wall_s > 0 && now - start > std::chrono::duration<double>(opts.max_wall_s)) {
          std::ostringstream o;
          o << engine.name() << " engine: the wall-time budget of " << opts.max_wall_s << " s ran out at t = " << engine.time()
            << " s of " << t_end << " s";
          throw std::runtime_error(o.str());
        }
        if (opts.progress && now - last_print > std::chrono::milliseconds(500) &&
            now - start > std::chrono::seconds(2)) {
          print_progress(engine.time(), t_end, std::chrono::duration<double>(now - start).count(), false);
          last_print = now;
          printed = true;
        }
      }
      const bool stopping = opts.stop && opts.stop->load();
      if (ckpt_due || (stopping && !opts.checkpoint_path.empty())) save_checkpoint();
      if (stopping) {
        if (!series_due) check_ledger(engine, out.ledger_start, sample());  // the series ends where the run stopped
        out.interrupted = true;
        break;
      }
    }
  } catch (const std::exception& ex) {
    // A guard stopped the run: keep what was recorded and write the state it stopped in
    // (DESIGN §7: a run that dies leaves a valid file), then report the error and where that state is.
    if (printed) std::fputc('\n', stderr);
    std::string msg = ex.what();
    if (writer && writer->failed()) {
      msg += "; " + writer->path() + " holds the impacts up to the last flush (read it with h5py's swmr=True, or after h5clear -s)";
    } else if (writer) {
      try {
        writer->flush();
        Summary f;
        f.set("message", msg);
        f.set("time_s", engine.time());
        writer->write_summary(f, "failure");
        writer->write_columns("failure/balls", ball_state_columns(engine.balls()));
        msg += "; the balls' state at the stop is in " + writer->path() + ", group /failure";
      } catch (const std::exception& io) {  // e.g. the disk is full: keep the first error, say what is saved
        msg += "; the failure report could not be written either (" + std::string(io.what()) + "); " + writer->path() +
               " holds the impacts up to the last flush";
      }
    }
    if (out.checkpoints > 0 || opts.resume)
      msg += "; the last checkpoint (t = " + std::to_string(out.checkpoints > 0 ? out.last_checkpoint_s : opts.resume->time_s) +
             " s) is in " + opts.checkpoint_path + ", for millsim run --resume once the cause is removed";
    throw std::runtime_error(msg);
  }
  engine.flush_open_impacts(sink);
  if (out.interrupted) out.tallies->end_window_at(engine.time());
  const double wall = wall_before + std::chrono::duration<double>(clock::now() - start).count();
  if (printed) print_progress(engine.time(), t_end, wall, true);
  out.ledger_end = engine.ledger();
  out.series.columns = {{"time_s", ts},        {"kinetic_J", kin},   {"rotational_J", rot},
                        {"potential_J", pot},  {"dissipated_J", diss}, {"wall_work_J", work},
                        {"stored_J", stored}};

  const Tallies& T = *out.tallies;
  Summary& s = out.summary;
  const double mb = scene.balls.total_mass_kg(), mp = scene.powder_mass_kg;
  const double Ed = T.rate_W(T.total);
  s.set("engine", std::string(engine.name()));
  s.set("n_balls", static_cast<long long>(scene.balls.count));
  s.set("ball_diameter_mm", 2e3 * scene.balls.radius_m);
  s.set("total_ball_mass_g", 1e3 * mb);
  s.set("powder_mass_g", 1e3 * mp);
  s.set("charge_ratio", mp > 0 ? mb / mp : NAN);
  s.set("restitution", scene.material.restitution);
  s.set("friction", scene.material.friction);
  s.set("seed", static_cast<long long>(scene.run.seed));
  s.set("simulated_s", engine.time());
  if (out.interrupted) s.set("interrupted_at_s", engine.time());
  s.set("measured_s", T.window_s());
  s.set("E_d_W", Ed);
  s.set("E_d_stderr_W", T.rate_stderr_W());
  s.set("E_d_head_on_W", T.rate_W(T.head_on));
  s.set("E_d_glancing_W", T.rate_W(T.glancing));
  s.set("E_d_ball_ball_W", T.rate_W(T.ball_ball));
  s.set("E_d_ball_wall_W", T.rate_W(T.ball_wall));
  s.set("E_d_ball_side_W", T.rate_W(T.ball_side));
  s.set("E_d_ball_cap_W", T.rate_W(T.ball_cap));
  s.set("E_d_normal_W", T.normal_J / T.window_s());
  s.set("E_d_tangential_W", T.tangential_J / T.window_s());
  s.set("E_d_short_contacts_W", T.rate_W(T.short_contacts));
  s.set("E_d_long_contacts_W", T.rate_W(T.long_contacts));
  s.set("short_contact_max_s", engine.short_contact_s());
  s.set("impacts", static_cast<long long>(T.total.count));
  s.set("impacts_head_on", static_cast<long long>(T.head_on.count));
  s.set("impacts_ball_ball", static_cast<long long>(T.ball_ball.count));
  s.set("impacts_ball_wall", static_cast<long long>(T.ball_wall.count));
  s.set("impacts_open_at_end", static_cast<long long>(T.open_at_end));
  s.set("collision_rate_per_s", T.frequency_per_s(T.total));
  s.set("collision_rate_ball_ball_per_s", T.frequency_per_s(T.ball_ball));
  s.set("collision_rate_ball_wall_per_s", T.frequency_per_s(T.ball_wall));
  s.set("head_on_dissipation_share", Ed > 0 ? T.rate_W(T.head_on) / Ed : NAN);
  s.set("impacts_fraction_above_1e-5_J", T.fraction_at_or_above(1e-5));
  s.set("impacts_fraction_above_1e-2_J", T.fraction_at_or_above(1e-2));
  s.set("mean_impact_energy_J", T.total.count ? T.total.energy_J / static_cast<double>(T.total.count) : NAN);
  // Milling-dose quantities (DESIGN §3): C_R m_p / E_d = m_b / E_d, and D_m = E_d t / m_p.
  s.set("mb_over_E_d_kg_per_W", Ed > 0 ? mb / Ed : NAN);
  s.set("mb_over_E_d_head_on_kg_per_W", T.head_on.energy_J > 0 ? mb / T.rate_W(T.head_on) : NAN);
  s.set("mb_over_E_d_glancing_kg_per_W", T.glancing.energy_J > 0 ? mb / T.rate_W(T.glancing) : NAN);
  s.set("milling_dose_rate_W_per_kg", mp > 0 ? Ed / mp : NAN);
  const EnergyLedger &a = out.ledger_start, &b = out.ledger_end;
  s.set("ledger_wall_work_J", b.wall_work_J - a.wall_work_J);
  s.set("ledger_delta_kinetic_J", b.kinetic_J - a.kinetic_J);
  s.set("ledger_delta_rotational_J", b.rotational_J - a.rotational_J);
  s.set("ledger_delta_potential_J", b.potential_J - a.potential_J);
  s.set("ledger_dissipated_J", b.dissipated_J - a.dissipated_J);
  s.set("ledger_stored_J", b.stored_J - a.stored_J);
  s.set("ledger_residual_J", ledger_residual_J(a, b));
  s.set("ledger_residual_rel", ledger_residual_rel(a, b));
  const EngineCounters c = engine.counters();
  s.set("wall_time_s", wall);
  s.set("steps", static_cast<long long>(c.steps));
  s.set("events", static_cast<long long>(c.events));
  for (const auto& [k, v] : c.extra) s.set(k, v);
  for (const auto& [k, v] : engine.numerical_settings()) s.set(k, v);

  if (writer) {
    writer->flush();
    writer->write_summary(s);
    writer->write_columns("series", out.series);
    writer->write_columns("spectra/energy", Columns{{{"edges_J", T.energy_edges_J()}, {"fraction_of_impacts", T.energy_fraction()}}});
    writer->write_columns("spectra/angle", Columns{{{"edges_deg", T.angle_edges_deg()},
                                                    {"fraction_of_dissipation", T.angle_energy_fraction()},
                                                    {"fraction_of_impacts", T.angle_count_fraction()}}});
  }
  return out;
}

std::string readable_summary(const Summary& s) {
  std::ostringstream o;
  for (const auto& [k, v] : s.items) {
    o << "  " << std::left << std::setw(34) << k << " ";
    if (auto d = std::get_if<double>(&v)) o << std::setprecision(6) << *d;
    else if (auto n = std::get_if<long long>(&v)) o << *n;
    else o << std::get<std::string>(v);
    o << "\n";
  }
  return o.str();
}

std::string summary_json(const Summary& s) {
  JsonObject j;
  for (const auto& [k, v] : s.items) {
    if (auto d = std::get_if<double>(&v)) j.add(k, *d);
    else if (auto n = std::get_if<long long>(&v)) j.add(k, *n);
    else j.add(k, std::get<std::string>(v));
  }
  return j.str();
}

}  // namespace millsim

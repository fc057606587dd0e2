#include "run/run_file_observer.hpp"

#include "run/ball_columns.hpp"

namespace millsim {

void RunFileObserver::load(StateReader& in) {
  std::vector<Impact> buffered;
  in.get(buffered);
  writer_.consume(buffered);  // back into the writer's buffer: the same chunks follow
}

void RunFileObserver::on_failure(const RunContext& ctx, std::string& msg) noexcept {
  // Keep what was recorded and write the state the run stopped in (docs/model.md §7: a run that dies
  // leaves a valid file).
  try {
    if (writer_.failed()) {
      msg += "; " + writer_.path() + " holds the impacts up to the last flush (read it with h5py's swmr=True, or after h5clear -s)";
      return;
    }
    try {
      writer_.flush();
      ValueList f;
      f.set("message", msg);
      f.set("time_s", ctx.engine.time());
      writer_.write_values(f, "failure");
      writer_.write_columns("failure/balls", ball_state_columns(ctx.engine.balls()));
      msg += "; the balls' state at the stop is in " + writer_.path() + ", group /failure";
    } catch (const std::exception& io) {  // e.g. the disk is full: keep the first error, say what is saved
      msg += "; the failure report could not be written either (" + std::string(io.what()) + "); " + writer_.path() +
             " holds the impacts up to the last flush";
    }
  } catch (...) {  // out of memory composing the message: the first error stands
  }
}

void RunFileObserver::finish(const RunContext&, RunOutcome& out) {
  writer_.flush();
  writer_.write_values(out.summary.to_values(), "summary");
  writer_.write_columns("series", out.series);
  for (const auto& [group, columns] : out.groups) writer_.write_columns(group, columns);
}

}  // namespace millsim

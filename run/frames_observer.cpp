#include "run/frames_observer.hpp"

#include <cmath>

namespace millsim {

std::uint64_t frames_in_run(double duration_s, double every_s) {
  if (!(every_s > 0) || !(duration_s >= 0)) return 0;
  auto k = static_cast<std::uint64_t>(std::floor(duration_s / every_s));
  while (static_cast<double>(k + 1) * every_s <= duration_s) ++k;  // the division may round either way
  while (k > 0 && static_cast<double>(k) * every_s > duration_s) --k;
  return k + 1;
}

void FramesObserver::on_tick(const RunContext& ctx) {
  const BallsView b = ctx.engine.balls();
  const double t = ctx.engine.time();
  writer_.write_frame(t, b.position, b.velocity, b.spin, 2 * ctx.scene.balls.radius_m, motion_.at(t), ctx.scene.vial.radius_m,
                      ctx.scene.vial.length_m);
}

}  // namespace millsim

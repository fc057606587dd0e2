#include "run/frames_observer.hpp"

namespace millsim {

void FramesObserver::on_tick(const RunContext& ctx) {
  const BallsView b = ctx.engine.balls();
  const double t = ctx.engine.time();
  writer_.write_frame(t, b.position, b.velocity, b.spin, 2 * ctx.scene.balls.radius_m, motion_.at(t), ctx.scene.vial.radius_m,
                      ctx.scene.vial.length_m);
}

}  // namespace millsim

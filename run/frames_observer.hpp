#pragma once
// Frames (/frames): the balls and the vial at fixed simulated-time intervals. Reaching a frame
// time is one more advance_to, which changes nothing in either engine's trajectory.
#include "run/observer.hpp"

namespace millsim {

/// How many frames a run of `duration_s` with a frame every `every_s` writes at most: one at the
/// start and one at each k * every_s <= duration_s (the driver's clock, compared as it does).
std::uint64_t frames_in_run(double duration_s, double every_s);

class FramesObserver final : public Observer {
 public:
  FramesObserver(H5RunWriter& writer, const Scene& scene, double every_s) : writer_(writer), motion_(scene), every_s_(every_s) {
    writer_.plan_frames(frames_in_run(scene.run.duration_s, every_s));
  }
  double interval_s() const override { return every_s_; }
  void on_start(const RunContext& ctx) override { on_tick(ctx); }
  void on_tick(const RunContext& ctx) override;

 private:
  H5RunWriter& writer_;
  VialMotion motion_;
  double every_s_;
};

}  // namespace millsim

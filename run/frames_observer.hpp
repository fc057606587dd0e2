#pragma once
// Frames (/frames): the balls and the vial at fixed simulated-time intervals. Reaching a frame
// time is one more advance_to, which changes nothing in either engine's trajectory.
#include "run/observer.hpp"

namespace millsim {

class FramesObserver final : public Observer {
 public:
  FramesObserver(H5RunWriter& writer, const Scene& scene, double every_s) : writer_(writer), motion_(scene), every_s_(every_s) {}
  double interval_s() const override { return every_s_; }
  void on_start(const RunContext& ctx) override { on_tick(ctx); }
  void on_tick(const RunContext& ctx) override;

 private:
  H5RunWriter& writer_;
  VialMotion motion_;
  double every_s_;
};

}  // namespace millsim

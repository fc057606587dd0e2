#pragma once
// The balls' state as readable columns (lab frame, SI): for a checkpoint's /balls and a failed
// run's /failure/balls.
#include "core/engine.hpp"
#include "io/run_file.hpp"

namespace millsim {

inline Columns ball_state_columns(const BallsView& b) {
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

}  // namespace millsim

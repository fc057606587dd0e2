#pragma once
// Parts both engines use, defined once: the impact record's builder, the buffer that hands
// closed impacts to the sink in batches, the stopwatch of advance_to, and the guard that every
// ball is finite and inside the cavity.
#include "core/cavity.hpp"
#include "core/impact.hpp"
#include "core/vial_motion.hpp"

#include <chrono>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

namespace millsim {

/// How two surfaces meet (docs/model.md §3): from the centres' relative velocity (for a wall, the ball's
/// centre against the wall's velocity at the contact point) its normal component g_n (< 0
/// approaching) and tangential speed v_t, which give the impact angle; and the slip speed of
/// the contact points (spin included), which friction acts on.
struct Approach {
  double g_n = 0, v_t = 0, v_slip = 0;
};
inline Approach approach_of(const Vec3& n, const Vec3& g_centres, const Vec3& g_contact) {
  const double g_n = g_centres.dot(n);
  return {g_n, (g_centres - g_n * n).norm(), (g_contact - g_contact.dot(n) * n).norm()};
}

/// The impact record at first touch: when, which pair or wall, where in the vial (body frame),
/// and the approach: v_n = -g_n (0 if not approaching), v_t, the angle, the slip speed.
inline Impact impact_at_touch(double t, ImpactKind kind, std::int32_t i, std::int32_t j, const Vec3& contact_body,
                              const Approach& a) {
  Impact im;
  im.t = t;
  im.kind = kind;
  im.i = i;
  im.j = j;
  im.contact_x_m = contact_body.x();
  im.contact_y_m = contact_body.y();
  im.contact_z_m = contact_body.z();
  im.v_n_m_s = a.g_n < 0 ? -a.g_n : 0.0;
  im.v_t_m_s = a.v_t;
  im.v_slip_m_s = a.v_slip;
  im.impact_angle_deg = impact_angle_deg(a.v_t, a.g_n);
  return im;
}

/// The impact's dissipation, normal and tangential, and their sum.
inline void set_dissipation(Impact& im, double normal_J, double tangential_J) {
  im.dissipated_normal_J = normal_J;
  im.dissipated_tangential_J = tangential_J;
  im.dissipated_J = normal_J + tangential_J;
}

/// Closed impacts waiting for the sink: handed over in batches (one virtual call per batch).
class ImpactBuffer {
 public:
  static constexpr std::size_t kBatch = 8192;
  ImpactBuffer() { pending_.reserve(2 * kBatch); }
  void push(const Impact& im) { pending_.push_back(im); }
  bool full() const { return pending_.size() >= kBatch; }
  bool empty() const { return pending_.empty(); }
  void flush(ImpactSink& sink) {
    if (pending_.empty()) return;
    sink.consume(pending_);
    pending_.clear();
  }

 private:
  std::vector<Impact> pending_;
};

/// Adds the wall time of its scope to `total_s` (an engine's time inside advance_to).
class ScopedStopwatch {
 public:
  explicit ScopedStopwatch(double& total_s) : total_s_(total_s), start_(std::chrono::steady_clock::now()) {}
  ScopedStopwatch(const ScopedStopwatch&) = delete;
  ScopedStopwatch& operator=(const ScopedStopwatch&) = delete;
  ~ScopedStopwatch() { total_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  double& total_s_;
  std::chrono::steady_clock::time_point start_;
};

/// Guard (docs/model.md §7): throws std::runtime_error for the first ball whose state is not finite or
/// whose centre lies further than tolerance_m outside the cavity shrunk by radius_m, naming the
/// engine, the ball, the time and the likely cause (likely_cause() is called only then).
template <class Cause>
void check_balls_inside(const char* engine_label, const VialState& vial, const VialGeometry& shape, std::span<const Vec3> x,
                        std::span<const Vec3> v, std::span<const Vec3> w, double radius_m, double tolerance_m, double t,
                        Cause&& likely_cause) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    const bool finite = x[i].allFinite() && v[i].allFinite() && w[i].allFinite();
    const double out = finite ? max_wall_overlap(cavity_coords(vial.centre, vial.axis, x[i]), vial.axis, radius_m, shape) : 0.0;
    if (finite && out <= tolerance_m) continue;
    std::ostringstream o;
    o << engine_label << " engine: ball " << i;
    if (finite) o << " left the cavity by " << out << " m";
    else o << " has a non-finite state";
    o << " at t = " << t << " s; the likely cause is " << likely_cause();
    throw std::runtime_error(o.str());
  }
}

}  // namespace millsim

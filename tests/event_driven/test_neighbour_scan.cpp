// The event engine's neighbour scan, first pass (docs/model.md §5.4), as a pure function: the
// balls it keeps against the geometry of the pairs' straight relative paths, its times against
// the contact equation, and the AVX2 copy giving the baseline's bits.
#include "event_driven/neighbour_scan.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

TEST_SUITE_BEGIN("unit/event_driven/neighbour_scan");

using namespace millsim;
using namespace millsim::event;

namespace {

const Vec3 kScanGravity(0.4, -0.3, -9.81);
constexpr double kScanSigma = 2.36e-3;  // one ball diameter [m]
constexpr double kScanNow = 0.0123;     // the scan's time [s]

/// Random arcs around a probe ball (within a few diameters, speeds up to 1 m/s, started up to
/// 1 ms before the scan), with the cases that matter planted: the probe's own arc, an
/// overlapping ball approaching and one leaving, a head-on approach, and a NaN arc.
struct ArcScene {
  std::vector<HotBall> hot;
  Vec3 x, v;  // the probe at kScanNow
  explicit ArcScene(std::size_t n, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1), back(0, 1e-3);
    const HotBall probe{Vec3(0.001, -0.002, 0.0005), Vec3(0.3, 0.1, -0.2), kScanNow - 2e-4, 7};
    x = probe.position(kScanNow, kScanGravity), v = probe.velocity(kScanNow, kScanGravity);
    for (std::size_t j = 0; j < n; ++j) {
      HotBall b{probe.x0 + 3 * kScanSigma * Vec3(u(rng), u(rng), u(rng)), Vec3(u(rng), u(rng), u(rng)), kScanNow - back(rng),
                static_cast<std::uint64_t>(j) * 3};
      switch (j % 11) {
        case 3: b = probe; break;  // the probe itself
        case 5: {                  // overlapping and approaching: contact now
          const Vec3 p = x + Vec3(0.9 * kScanSigma, 0, 0);
          b = {p, v + Vec3(-0.5, 0, 0), kScanNow, 1};
          break;
        }
        case 6: b = {x + Vec3(0, 0.9 * kScanSigma, 0), v + Vec3(0, 0.5, 0), kScanNow, 2}; break;  // overlapping, leaving
        case 7: b = {x + Vec3(0, 0, 3 * kScanSigma), v + Vec3(0, 0, -1.0), kScanNow, 4}; break;  // head-on
        case 9: b.x0.y() = std::numeric_limits<double>::quiet_NaN(); break;
        default: break;
      }
      hot.push_back(b);
    }
  }
  std::vector<Meeting> scan(const std::vector<std::uint32_t>* near, std::size_t count, LoopCopy copy) const {
    std::vector<Meeting> out(count + 1);
    const std::uint32_t met = meeting_balls(static_cast<std::uint32_t>(count), near ? near->data() : nullptr, hot.data(),
                                            kScanNow, x, v, kScanGravity, kScanSigma, out.data(), copy);
    out.resize(met);
    return out;
  }
};

bool same_bits(const std::vector<Meeting>& a, const std::vector<Meeting>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double pa[3] = {a[k].approach.b, a[k].approach.c, a[k].approach.disc};
    const double pb[3] = {b[k].approach.b, b[k].approach.c, b[k].approach.disc};
    if (a[k].ball != b[k].ball || std::memcmp(pa, pb, sizeof pa) != 0) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("meeting_balls keeps, in order, exactly the neighbours whose straight relative path reaches contact") {
  const ArcScene sc(200, 3);
  const std::vector<Meeting> got = sc.scan(nullptr, sc.hot.size(), LoopCopy::baseline);
  std::size_t at = 0, kept = 0, checked = 0;
  for (std::uint32_t j = 0; j < sc.hot.size(); ++j) {
    // Independent geometry: the closest approach of the relative path dx + dv s, s >= 0.
    const Vec3 dx = sc.x - sc.hot[j].position(kScanNow, kScanGravity), dv = sc.v - sc.hot[j].velocity(kScanNow, kScanGravity);
    const bool listed = at < got.size() && got[at].ball == j;
    if (listed) ++at;
    if (!dx.allFinite()) {
      CHECK_FALSE(listed);  // a NaN arc is never a contact
      continue;
    }
    const double s_closest = dv.squaredNorm() > 0 ? std::max(0.0, -dx.dot(dv) / dv.squaredNorm()) : 0.0;
    const double closest = (dx + s_closest * dv).norm();
    const bool approaching = dx.dot(dv) < 0;
    if (approaching && std::fabs(closest - kScanSigma) < 1e-9 * kScanSigma) continue;  // grazing: either answer
    const bool want = approaching && closest <= kScanSigma;
    CAPTURE(j);
    CHECK(listed == want);
    ++checked;
    if (!listed) continue;
    ++kept;
    // its time: contact now when overlapping, else |dx + dv s| = sigma at s
    const double s = got[at - 1].approach.time();
    if (dx.norm() <= kScanSigma) {
      CHECK(s == 0.0);
    } else {
      CHECK(s > 0);
      CHECK((dx + s * dv).norm() == doctest::Approx(kScanSigma).epsilon(1e-9));
    }
  }
  CHECK(at == got.size());  // nothing listed out of order or twice
  CHECK(kept > 20);         // the scene has meetings to find
  CHECK(checked > 150);
  // the planted cases
  for (const Meeting& m : got) CHECK(m.ball % 11 != 3);  // the probe's own arc
  auto listed = [&](std::uint32_t j) {
    for (const Meeting& m : got)
      if (m.ball == j) return true;
    return false;
  };
  CHECK(listed(5));
  CHECK_FALSE(listed(6));
  CHECK(listed(7));
  CHECK_FALSE(listed(9));
}

TEST_CASE("meeting_balls: the AVX2 copy gives the baseline's bits, with and without a list of neighbours") {
  const ArcScene sc(61, 11);
  if (!avx2_copy_available()) {
    MESSAGE("no AVX2 copy in this build or on this CPU: only the refusal is checked");
    CHECK_THROWS_WITH_AS(sc.scan(nullptr, 4, LoopCopy::avx2), doctest::Contains("AVX2"), std::invalid_argument);
    return;
  }
  std::vector<std::uint32_t> near;
  for (std::uint32_t k = 0; k < sc.hot.size(); ++k) near.push_back((k * 17) % static_cast<std::uint32_t>(sc.hot.size()));
  for (const std::size_t count : {0u, 1u, 3u, 4u, 5u, 8u, 9u, 61u}) {
    CAPTURE(count);
    const std::vector<Meeting> base = sc.scan(nullptr, count, LoopCopy::baseline);
    CHECK(same_bits(base, sc.scan(nullptr, count, LoopCopy::avx2)));
    CHECK(same_bits(sc.scan(&near, count, LoopCopy::baseline), sc.scan(&near, count, LoopCopy::avx2)));
    if (count == 61) CHECK(base.size() > 5);
  }
}

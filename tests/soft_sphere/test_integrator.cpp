// The soft engine's sweeps over the balls as pure functions (docs/model.md §4.6): the values of
// one kick-and-drift, the scan's list and largest displacement against the cavity's own test,
// and the AVX2 copies giving the baseline's bits.
#include "soft_sphere/integrator.hpp"

#include "core/cavity.hpp"

#include "test_util.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

TEST_SUITE_BEGIN("unit/soft_sphere/integrator");

using namespace millsim;
using namespace millsim::soft;

namespace {
struct Coords {
  std::vector<double> x, v, f, w, tq;
  explicit Coords(std::size_t n3, unsigned seed) : x(n3), v(n3), f(n3), w(n3), tq(n3) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    for (std::vector<double>* a : {&x, &v, &f, &w, &tq})
      for (double& e : *a) e = u(rng) * 1e-3;
  }
  void run(double dt, bool pending, bool friction, LoopCopy path) {
    const double h = 0.5 * dt;
    kick_and_drift(x.size(), x.data(), v.data(), f.data(), w.data(), tq.data(), dt, h / 0.0137, h / 3.1e-7,
                   Vec3(0.3, -0.2, -9.81) * h, pending, friction, path);
  }
  bool same_bits(const Coords& o) const {
    auto eq = [](const std::vector<double>& a, const std::vector<double>& b) {
      // memcmp may not be given the null data() of an empty vector, even for 0 bytes
      return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
    };
    return eq(x, o.x) && eq(v, o.v) && eq(f, o.f) && eq(w, o.w) && eq(tq, o.tq);
  }
};
}  // namespace

TEST_CASE("kick_and_drift: one and two kicks, the drift with the new velocity, forces spent") {
  // Numbers exact in binary: v = 1, f = 2, kick_v = 0.25, g_h = 0.5 per coordinate.
  for (const bool pending : {false, true})
    for (const bool friction : {false, true}) {
      const std::size_t n3 = 3 * 7;  // a block of four balls and three left over
      std::vector<double> x(n3, 0.0), v(n3, 1.0), f(n3, 2.0), w(n3, 1.0), tq(n3, 4.0);
      kick_and_drift(n3, x.data(), v.data(), f.data(), w.data(), tq.data(), 0.5, 0.25, 0.125, Vec3(0.5, 0.5, 0.5), pending,
                     friction, LoopCopy::baseline);
      const double v_end = pending ? 3.0 : 2.0;  // 1 + (0.25 * 2 + 0.5) per kick
      for (std::size_t k = 0; k < n3; ++k) {
        CHECK(v[k] == v_end);
        CHECK(x[k] == 0.5 * v_end);
        CHECK(f[k] == 0.0);
        CHECK(w[k] == (friction ? (pending ? 2.0 : 1.5) : 1.0));  // 1 + 0.125 * 4 per kick
        CHECK(tq[k] == (friction ? 0.0 : 4.0));
      }
    }
}

TEST_CASE("kick_and_drift: gravity's three components go to x, y and z of every ball") {
  const std::size_t balls = 9;  // two blocks of four and one left over
  std::vector<double> x(3 * balls, 0.0), v(3 * balls, 0.0), f(3 * balls, 0.0), w(3 * balls), tq(3 * balls);
  kick_and_drift(3 * balls, x.data(), v.data(), f.data(), w.data(), tq.data(), 1.0, 1.0, 1.0, Vec3(1, 2, 3), false, false);
  for (std::size_t b = 0; b < balls; ++b)
    for (int c = 0; c < 3; ++c) CHECK(v[3 * b + c] == c + 1.0);
}

TEST_CASE("half_kick is kick_and_drift's pending kick: a run that ends with it gives the fused sweep's bits") {
  // The soft engine's last step of advance_to ends with half_kick, and the next call's first
  // step starts without a pending kick; a run without the break fuses both into one sweep.
  for (const bool friction : {false, true})
    for (const LoopCopy path : {LoopCopy::baseline, LoopCopy::automatic}) {
      Coords fused(3 * 11, 7), split(3 * 11, 7);
      for (std::size_t k = 0; k < split.w.size(); k += 5) fused.tq[k] = split.tq[k] = -0.0;  // signed zeros as well
      fused.run(2e-6, true, friction, path);
      const double h = 1e-6;
      half_kick(split.v.size(), split.v.data(), split.f.data(), split.w.data(), split.tq.data(), h / 0.0137, h / 3.1e-7,
                Vec3(0.3, -0.2, -9.81) * h, friction);
      split.run(2e-6, false, friction, path);
      CHECK(fused.same_bits(split));
    }
}

TEST_CASE("kick_and_drift: the AVX2 copy gives the baseline's bits") {
  if (!avx2_copy_available()) {
    MESSAGE("no AVX2 copy in this build or on this CPU: only the refusal is checked");
    Coords c(3, 1);
    CHECK_THROWS_WITH_AS(c.run(1e-7, false, true, LoopCopy::avx2), doctest::Contains("AVX2"), std::invalid_argument);
    return;
  }
  for (const std::size_t balls : {0u, 1u, 3u, 4u, 5u, 924u})
    for (const bool pending : {false, true})
      for (const bool friction : {false, true}) {
        Coords a(3 * balls, static_cast<unsigned>(balls) + 7), b = a;
        for (int step = 0; step < 50; ++step) {
          a.run(1.03e-7, pending, friction, LoopCopy::baseline);
          b.run(1.03e-7, pending, friction, LoopCopy::avx2);
          // Restore forces so that later steps still kick with something.
          for (Coords* c : {&a, &b})
            for (std::size_t k = 0; k < c->f.size(); ++k) c->f[k] = 1e-3 * static_cast<double>(k % 5), c->tq[k] = 1e-9 * static_cast<double>(k % 3);
        }
        CAPTURE(balls);
        CAPTURE(pending);
        CAPTURE(friction);
        CHECK(a.same_bits(b));
      }
}

namespace {

/// Balls scattered through and around a vial of radius 10 mm and length 30 mm (centre c, a
/// tilted unit axis a; the balls' radius 1 mm), every fifth with a wall slot taken; x_list
/// within 50 um of x on each axis, and the bound on the displacement since the list 100 um.
struct ScanScene {
  std::size_t n;
  std::vector<double> x, x_build, x_list;
  double list_bound2 = 1e-8;
  std::vector<std::int32_t> slots;
  Vec3 c{0.001, -0.002, 0.0005}, a = Vec3(0.2, 0.3, 0.9).normalized();
  double side_free = 0.009, cap_free = 0.014;
  ScanScene(std::size_t balls, unsigned seed)
      : n(balls), x(3 * balls), x_build(3 * balls), x_list(3 * balls), slots(3 * balls, -1) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-0.016, 0.016), small(-2e-4, 2e-4), smaller(-5e-5, 5e-5);
    for (std::size_t k = 0; k < 3 * n; ++k) x[k] = u(rng), x_build[k] = x[k] + small(rng), x_list[k] = x[k] + smaller(rng);
    for (std::size_t b = 0; b < n; b += 5) slots[3 * b + b % 3] = static_cast<std::int32_t>(b);
  }
  /// Ball b's squared displacement since the build, in the scan's order.
  double disp2(std::size_t b) const {
    const double e0 = x[3 * b] - x_build[3 * b], e1 = x[3 * b + 1] - x_build[3 * b + 1], e2 = x[3 * b + 2] - x_build[3 * b + 2];
    return (e0 * e0 + e1 * e1) + e2 * e2;
  }
  DriftScan scan(std::vector<std::int32_t>& near, LoopCopy copy, bool build = true) const {
    near.assign(n + 1, -7);
    const DriftScan s = scan_drifted(n, x.data(), build ? x_build.data() : nullptr, x_list.data(), list_bound2, slots.data(), c,
                                     a, side_free, cap_free, 100, near.data(), copy);
    near.resize(s.near);
    return s;
  }
};
}  // namespace

TEST_CASE("scan_drifted: the balls with a wall slot taken or not clear_of_walls, and the largest displacement") {
  for (const std::size_t balls : {0u, 1u, 7u, 300u}) {
    const ScanScene sc(balls, 11);
    std::vector<std::int32_t> near;
    const DriftScan got = sc.scan(near, LoopCopy::baseline);
    double want_max = 0;
    std::vector<std::int32_t> want;
    std::size_t slot_only = 0;
    for (std::size_t b = 0; b < balls; ++b) {
      const Vec3 p = test::ball_at(sc.x, b), q = test::ball_at(sc.x_build, b);
      want_max = std::max(want_max, (p - q).squaredNorm());
      const bool slot = sc.slots[3 * b] >= 0 || sc.slots[3 * b + 1] >= 0 || sc.slots[3 * b + 2] >= 0;
      const bool clear = clear_of_walls(sc.c, sc.a, p, sc.side_free, sc.cap_free);
      if (slot || !clear) want.push_back(100 + static_cast<std::int32_t>(b));
      slot_only += slot && clear;
    }
    CAPTURE(balls);
    CHECK(got.max_disp2 == want_max);
    CHECK(near == want);
    CHECK(!got.beyond);  // every ball within 87 um of its listed place
    if (balls == 300) {  // the scene has balls of every kind
      CHECK(want.size() > 30);
      CHECK(want.size() < 270);
      CHECK(slot_only > 0);
    }
  }
}

TEST_CASE("scan_drifted: the AVX2 copy gives the baseline's list and maximum") {
  if (!avx2_copy_available()) {
    MESSAGE("no AVX2 copy in this build or on this CPU: only the refusal is checked");
    const ScanScene sc(4, 3);
    std::vector<std::int32_t> near;
    CHECK_THROWS_WITH_AS(sc.scan(near, LoopCopy::avx2), doctest::Contains("AVX2"), std::invalid_argument);
    return;
  }
  for (const std::size_t balls : {1u, 3u, 4u, 5u, 17u, 924u}) {
    const ScanScene sc(balls, static_cast<unsigned>(balls));
    std::vector<std::int32_t> base, avx2;
    const DriftScan s_base = sc.scan(base, LoopCopy::baseline), s_avx2 = sc.scan(avx2, LoopCopy::avx2);
    CAPTURE(balls);
    CHECK(std::memcmp(&s_base.max_disp2, &s_avx2.max_disp2, sizeof(double)) == 0);
    CHECK(base == avx2);
    CHECK(!s_avx2.beyond);
    // Without the build's positions: the same list, no displacement.
    std::vector<std::int32_t> base_free, avx2_free;
    const DriftScan f_base = sc.scan(base_free, LoopCopy::baseline, false), f_avx2 = sc.scan(avx2_free, LoopCopy::avx2, false);
    CHECK(f_base.max_disp2 == 0);
    CHECK(f_avx2.max_disp2 == 0);
    CHECK(base_free == base);
    CHECK(avx2_free == base);
  }
}

TEST_CASE("max_displacement2: the scan's largest displacement since the build, NaNs passed over") {
  for (const std::size_t balls : {0u, 1u, 5u, 17u, 924u}) {
    CAPTURE(balls);
    ScanScene sc(balls, 9);
    std::vector<std::int32_t> near;
    const double got = max_displacement2(balls, sc.x.data(), sc.x_build.data());
    CHECK(got == sc.scan(near, LoopCopy::automatic).max_disp2);
    if (balls > 0) {
      CHECK(got > 0);
      sc.x[3 * (balls - 1)] = std::numeric_limits<double>::quiet_NaN();  // the last ball, a NaN: the others' maximum
      double others = 0;
      for (std::size_t b = 0; b + 1 < balls; ++b) others = std::max(others, sc.disp2(b));
      CHECK(max_displacement2(balls, sc.x.data(), sc.x_build.data()) == others);
    }
  }
}

TEST_CASE("scan_drifted: a ball moved beyond the bound since the listing, or at a NaN position, is found by both copies") {
  std::vector<LoopCopy> copies{LoopCopy::baseline};
  if (avx2_copy_available()) copies.push_back(LoopCopy::avx2);
  for (const LoopCopy copy : copies)
    for (const std::size_t balls : {1u, 6u, 17u})
      for (std::size_t b = 0; b < balls; ++b) {  // in a block of four and among the last balls
        CAPTURE(static_cast<int>(copy));
        CAPTURE(balls);
        CAPTURE(b);
        std::vector<std::int32_t> near;
        ScanScene at(balls, 5), beyond(balls, 5), nan(balls, 5);
        auto moved2 = [&](const ScanScene& sc) {
          const double l0 = sc.x[3 * b] - sc.x_list[3 * b], l1 = sc.x[3 * b + 1] - sc.x_list[3 * b + 1],
                       l2 = sc.x[3 * b + 2] - sc.x_list[3 * b + 2];
          return (l0 * l0 + l1 * l1) + l2 * l2;
        };
        at.x_list[3 * b] = at.x[3 * b] + 3e-4;  // ball b 0.3 mm from its listed place, the bound exactly that
        at.list_bound2 = moved2(at);
        CHECK(!at.scan(near, copy).beyond);
        beyond.x_list[3 * b] = beyond.x[3 * b] + 3e-4;  // the bound the least amount short
        beyond.list_bound2 = std::nextafter(moved2(beyond), 0.0);
        CHECK(beyond.scan(near, copy).beyond);
        nan.x[3 * b + 1] = std::numeric_limits<double>::quiet_NaN();
        CHECK(nan.scan(near, copy).beyond);
        CHECK(!at.scan(near, copy, false).beyond);  // the same without the build's positions
        CHECK(beyond.scan(near, copy, false).beyond);
        CHECK(nan.scan(near, copy, false).beyond);
      }
}

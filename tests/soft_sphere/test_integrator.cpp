// Velocity Verlet's kicks and drift as a pure function (docs/model.md §4.6): the values of one
// sweep, and the AVX2 copy giving the baseline's bits.
#include "soft_sphere/integrator.hpp"

#include <doctest/doctest.h>

#include <array>
#include <cstring>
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
  void run(double dt, bool pending, bool friction, KickPath path) {
    const double h = 0.5 * dt;
    kick_and_drift(x.size(), x.data(), v.data(), f.data(), w.data(), tq.data(), dt, h / 0.0137, h / 3.1e-7,
                   Vec3(0.3, -0.2, -9.81) * h, pending, friction, path);
  }
  bool same_bits(const Coords& o) const {
    auto eq = [](const std::vector<double>& a, const std::vector<double>& b) {
      return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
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
                     friction, KickPath::baseline);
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

TEST_CASE("kick_and_drift: the AVX2 copy gives the baseline's bits") {
  if (!kick_avx2_available()) {
    MESSAGE("no AVX2 copy in this build or on this CPU: only the refusal is checked");
    Coords c(3, 1);
    CHECK_THROWS_WITH_AS(c.run(1e-7, false, true, KickPath::avx2), doctest::Contains("AVX2"), std::invalid_argument);
    return;
  }
  for (const std::size_t balls : {0u, 1u, 3u, 4u, 5u, 924u})
    for (const bool pending : {false, true})
      for (const bool friction : {false, true}) {
        Coords a(3 * balls, static_cast<unsigned>(balls) + 7), b = a;
        for (int step = 0; step < 50; ++step) {
          a.run(1.03e-7, pending, friction, KickPath::baseline);
          b.run(1.03e-7, pending, friction, KickPath::avx2);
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

TEST_SUITE_END();

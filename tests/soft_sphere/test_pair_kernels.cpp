// The soft engine's sweeps over the pairs as pure functions (docs/model.md §4.6): the pairs that
// touch, their distances and normals, and the tangential springs against their scalar forms, and
// the AVX2 copies giving the baseline's bits.
#include "soft_sphere/pair_kernels.hpp"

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

TEST_SUITE_BEGIN("unit/soft_sphere/pair_kernels");

using namespace millsim;
using namespace millsim::soft;

namespace {
/// Balls in a 6 mm box of radius 1 mm (contact at 2 mm) and a pair list over all of them, every
/// seventh pair holding a contact state; one ball at NaN.
struct PairScene {
  std::vector<double> x;
  std::vector<std::int32_t> pairs;  // i, j, state
  explicit PairScene(std::size_t balls, unsigned seed) : x(3 * balls) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 0.006);
    for (double& e : x) e = u(rng);
    if (balls > 5) x[3 * 5 + 1] = std::nan("");
    for (std::size_t i = 0; i < balls; ++i)
      for (std::size_t j = i + 1; j < balls; ++j) {
        const auto k = static_cast<std::int32_t>(pairs.size() / 3);
        pairs.insert(pairs.end(), {static_cast<std::int32_t>(i), static_cast<std::int32_t>(j), k % 7 == 3 ? k : -1});
      }
  }
  std::size_t count() const { return pairs.size() / 3; }
  /// The pairs within reach: every pair but those with k % 5 == 1, as (i, j, k).
  std::vector<std::int32_t> reach() const {
    std::vector<std::int32_t> r;
    for (std::size_t k = 0; k < count(); ++k)
      if (k % 5 != 1) r.insert(r.end(), {pairs[3 * k], pairs[3 * k + 1], static_cast<std::int32_t>(k)});
    return r;
  }
  std::vector<std::int32_t> touching(LoopCopy copy) const {
    const std::vector<std::int32_t> r = reach();
    std::vector<std::int32_t> out(r.size() / 3 + 1, -7);
    out.resize(pairs_touching(r.size() / 3, r.data(), pairs.data() + 2, x.data(), 0.002, out.data(), copy));
    return out;
  }
};
}  // namespace

TEST_CASE("pairs_touching: the pairs within reach closer than contact (a NaN distance too) or holding a state, in order") {
  for (const std::size_t balls : {0u, 2u, 3u, 40u}) {
    const PairScene sc(balls, 5);
    std::vector<std::int32_t> want;
    std::size_t close = 0, state_only = 0, nan = 0, out_of_reach = 0;
    for (std::size_t k = 0; k < sc.count(); ++k) {
      const std::int32_t* p = &sc.pairs[3 * k];
      const Vec3 a = test::ball_at(sc.x, static_cast<std::size_t>(p[0])), b = test::ball_at(sc.x, static_cast<std::size_t>(p[1]));
      const double d2 = (a - b).squaredNorm();  // the pair stage's own expression
      const bool is_close = d2 < 0.002 * 0.002, is_nan = std::isnan(d2), listed = k % 5 != 1;
      if (listed && (is_close || is_nan || p[2] >= 0)) want.push_back(static_cast<std::int32_t>(k));
      close += is_close, nan += is_nan, state_only += !is_close && !is_nan && p[2] >= 0;
      out_of_reach += !listed && (is_close || p[2] >= 0);
    }
    CAPTURE(balls);
    CHECK(sc.touching(LoopCopy::baseline) == want);
    if (balls == 40) {  // the scene has pairs of every kind, and some left out of reach
      CHECK(close > 10);
      CHECK(nan == 39);
      CHECK(state_only > 10);
      CHECK(out_of_reach > 10);
      CHECK(want.size() < sc.count() / 2);
    }
  }
}

TEST_CASE("pairs_touching: the AVX2 copy gives the baseline's list") {
  if (!avx2_copy_available()) {
    MESSAGE("no AVX2 copy in this build or on this CPU: only the refusal is checked");
    CHECK_THROWS_WITH_AS(PairScene(4, 1).touching(LoopCopy::avx2), doctest::Contains("AVX2"), std::invalid_argument);
    return;
  }
  for (const std::size_t balls : {2u, 3u, 4u, 5u, 40u, 200u}) {
    const PairScene sc(balls, static_cast<unsigned>(balls));
    CAPTURE(balls);
    CHECK(sc.touching(LoopCopy::baseline) == sc.touching(LoopCopy::avx2));
  }
}

TEST_SUITE_END();

namespace {
/// Springs in every state Walton's step meets, driven through `steps` steps of a batch: fresh
/// (zero), normal force rising and falling and gone, the slip reversing, sliding at the cap, no
/// slip at all (every 7th entry at some steps), and as many entries as `count` (the AVX2 copy's
/// last entries take the baseline).
struct SpringScene {
  std::vector<TangentialSpring> springs;
  std::vector<double> work_sum;
  explicit SpringScene(std::size_t count) : springs(count), work_sum(count, 0.0) {}
  /// direct: tangential_update itself, entry by entry, instead of the batch.
  void run(int steps, const TangentialLaw& law, LoopCopy copy, unsigned seed, bool direct = false) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    TangentialBatch batch;
    for (int step = 0; step < steps; ++step) {
      batch.clear();
      batch.reserve(springs.size());
      std::vector<std::size_t> entry(springs.size());
      for (std::size_t e = 0; e < springs.size(); ++e) {
        const Vec3 n = Vec3(u(rng), u(rng), u(rng) + 0.1).normalized();
        // slip of 1e-9 to 1e-6 m: small ones stick, large ones slide (mu N / kt0 ~ 1e-7 m)
        const double size = std::pow(10.0, -9.0 + 3.0 * (0.5 + 0.5 * u(rng)));
        Vec3 ds = size * Vec3(u(rng), u(rng), u(rng));
        if ((e + static_cast<std::size_t>(step)) % 7 == 0) ds = 0.3 * ds.dot(n) * n;  // along n only: no slip
        double N = 0.2 * (1.0 + std::sin(0.05 * step + static_cast<double>(e)));  // rises and falls, touches 0
        if ((e + static_cast<std::size_t>(step)) % 11 == 0) N = 0;
        if (direct) work_sum[e] += tangential_update(springs[e], n, ds, N, law);
        else entry[e] = batch.add(springs[e], n, ds, N);
      }
      if (direct) continue;
      update_springs(batch, law, copy);
      for (std::size_t e = 0; e < springs.size(); ++e) work_sum[e] += batch.work(entry[e]);
    }
  }
  bool same_bits(const SpringScene& o) const {
    return springs.size() == o.springs.size() &&
           std::memcmp(springs.data(), o.springs.data(), springs.size() * sizeof(TangentialSpring)) == 0 &&
           std::memcmp(work_sum.data(), o.work_sum.data(), work_sum.size() * sizeof(double)) == 0;
  }
};
}  // namespace

TEST_CASE("update_springs: tangential_update for every entry; the AVX2 copy gives its bits") {
  const TangentialLaw walton{2.1e6, 0.4, true};
  {  // the baseline is tangential_update itself, entry by entry
    SpringScene batch(6), direct(6), untouched(6);
    batch.run(30, walton, LoopCopy::baseline, 3);
    direct.run(30, walton, LoopCopy::baseline, 3, true);
    CHECK(batch.same_bits(direct));
    CHECK_FALSE(batch.same_bits(untouched));  // and the springs were written
  }
  if (!avx2_copy_available()) {
    MESSAGE("no AVX2 copy in this build or on this CPU: only the refusal is checked");
    TangentialBatch empty;
    CHECK_THROWS_WITH_AS(update_springs(empty, walton, LoopCopy::avx2), doctest::Contains("AVX2"), std::invalid_argument);
    return;
  }
  std::size_t slid = 0, reversed_or_softened = 0;
  for (const std::size_t count : {1u, 3u, 4u, 5u, 6u, 7u, 8u, 12u, 13u, 131u}) {
    SpringScene a(count), b(count);
    a.run(400, walton, LoopCopy::baseline, 11 + static_cast<unsigned>(count));
    b.run(400, walton, LoopCopy::avx2, 11 + static_cast<unsigned>(count));
    CAPTURE(count);
    CHECK(a.same_bits(b));
    for (const TangentialSpring& s : a.springs) {
      slid += std::abs(s.force.norm() - 0.4 * s.normal_prev) < 1e-12 * (1 + s.normal_prev);
      reversed_or_softened += s.reversal.squaredNorm() > 0;
    }
  }
  CHECK(slid > 0);                  // the scene reaches the cap
  CHECK(reversed_or_softened > 0);  // and keeps reversal points
  // Other laws go to the baseline in either copy.
  for (const TangentialLaw law : {TangentialLaw{2.1e6, 0.4, false}, TangentialLaw{2.1e6, 0.4, true, 0.5}}) {
    SpringScene a(9), b(9);
    a.run(50, law, LoopCopy::baseline, 5);
    b.run(50, law, LoopCopy::avx2, 5);
    CHECK(a.same_bits(b));
  }
}

TEST_CASE("pair_normals: the distance and unit normal of the Vec3 forms; the AVX2 copy gives their bits") {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  const std::size_t balls = 40;
  std::vector<double> x(3 * balls);
  for (double& c : x) c = u(rng);
  std::vector<std::int32_t> pairs, touching;  // every pair (i < j) of the first 12 balls, in a shuffled selection
  for (std::int32_t i = 0; i < 12; ++i)
    for (std::int32_t j = i + 1; j < 12; ++j) pairs.insert(pairs.end(), {i, j, -1});
  for (std::int32_t k = 0; k < static_cast<std::int32_t>(pairs.size() / 3); k += 2) touching.push_back(k);
  std::shuffle(touching.begin(), touching.end(), rng);
  auto run = [&](std::size_t count, LoopCopy copy, std::vector<double>& out) {
    out.assign(4 * count, -1.0);
    double* const n[3] = {out.data() + count, out.data() + 2 * count, out.data() + 3 * count};
    pair_normals(count, touching.data(), pairs.data(), x.data(), out.data(), n, copy);
  };
  std::vector<double> base, fast;
  run(touching.size(), LoopCopy::baseline, base);
  const std::size_t m = touching.size();
  for (std::size_t e = 0; e < m; ++e) {
    const std::int32_t* p = &pairs[3 * static_cast<std::size_t>(touching[e])];
    const Vec3 d = Vec3(x[3 * p[0]], x[3 * p[0] + 1], x[3 * p[0] + 2]) - Vec3(x[3 * p[1]], x[3 * p[1] + 1], x[3 * p[1] + 2]);
    CHECK(base[e] == d.norm());
    CHECK(base[m + e] == d.x() / d.norm());
    CHECK(base[2 * m + e] == d.y() / d.norm());
    CHECK(base[3 * m + e] == d.z() / d.norm());
  }
  if (!avx2_copy_available()) {
    MESSAGE("no AVX2 copy in this build or on this CPU: only the refusal is checked");
    CHECK_THROWS_WITH_AS(run(1, LoopCopy::avx2, fast), doctest::Contains("AVX2"), std::invalid_argument);
    return;
  }
  for (const std::size_t count : {0u, 1u, 4u, 7u, 33u}) {
    run(count, LoopCopy::baseline, base);
    run(count, LoopCopy::avx2, fast);
    CAPTURE(count);
    CHECK((count == 0 || std::memcmp(base.data(), fast.data(), base.size() * sizeof(double)) == 0));
  }
}

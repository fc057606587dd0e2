// The soft engine's parts as units: the balls numbered again in space (soft_sphere/ball_state),
// the pair lists and their contacts carried over a rebuild (soft_sphere/pair_lists), and the
// threads' partition whose sums keep the one-thread order (soft_sphere/thread_partition).
#include "soft_sphere/ball_state.hpp"
#include "soft_sphere/neighbor_list.hpp"
#include "soft_sphere/pair_lists.hpp"
#include "soft_sphere/thread_partition.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <set>
#include <utility>
#include <vector>

TEST_SUITE_BEGIN("unit/soft_sphere/parts");

using namespace millsim;
using namespace millsim::soft;

namespace {
/// n balls of radius r in a loose random bed (a cube of side 3 r n^(1/3)).
std::vector<Vec3> random_bed(std::size_t n, double r, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 3 * r * std::cbrt(static_cast<double>(n)));
  std::vector<Vec3> x(n);
  for (Vec3& p : x) p = Vec3(u(rng), u(rng), u(rng));
  return x;
}
BallState balls_at(const std::vector<Vec3>& x) {
  BallSetup setup{x, std::vector<Vec3>(x.size()), std::vector<Vec3>(x.size())};
  for (std::size_t b = 0; b < x.size(); ++b) setup.velocity[b] = Vec3(b, 0, 0), setup.spin[b] = Vec3(0, b, 0);
  return BallState(std::move(setup));
}
}  // namespace

TEST_CASE("ball state: slots numbered again carry every ball's arrays, its number and its wall contacts") {
  const std::vector<Vec3> x = random_bed(40, 1e-3, 3);
  BallState balls = balls_at(x);
  for (std::size_t b = 0; b < 40; ++b) balls.wall_contact[3 * b + 1] = static_cast<std::int32_t>(100 + b);
  NeighborList nl;
  const std::vector<std::int32_t> order(nl.order_in_space(balls.x, 2.2e-3).begin(), nl.order_in_space(balls.x, 2.2e-3).end());
  REQUIRE_FALSE(std::is_sorted(order.begin(), order.end()));  // the renumbering moves balls
  const std::span<const std::int32_t> new_slot = balls.renumber(order);
  for (std::size_t s = 0; s < 40; ++s) {
    const std::int32_t b = balls.id[s];  // the ball now in slot s
    CHECK(b == order[s]);
    CHECK(new_slot[b] == static_cast<std::int32_t>(s));
    CHECK(balls.x[s] == x[b]);
    CHECK(balls.v[s].x() == b);
    CHECK(balls.w[s].y() == b);
    CHECK(balls.wall_contact[3 * s] == -1);
    CHECK(balls.wall_contact[3 * s + 1] == 100 + b);
  }
  std::vector<Vec3> xs, vs, ws;
  balls.by_number(xs, vs, ws);
  CHECK(xs == x);  // the view names each ball as placed
  for (std::size_t b = 0; b < 40; ++b) CHECK(vs[b].x() == static_cast<double>(b));
}

TEST_CASE("pair lists: a rebuild carries each surviving pair's contact over and frees the rest; renumbering keeps them") {
  ContactPool pool;
  PairLists lists(1e-5);
  const std::int32_t a = pool.acquire({}), b = pool.acquire({}), c = pool.acquire({});
  lists.pairs() = {{0, 1, a}, {0, 3, -1}, {1, 2, b}, {2, 3, c}};
  // Renumbered 0 -> 3, 1 -> 2, 2 -> 1, 3 -> 0: the same pairs, i < j, sorted again.
  const std::vector<std::int32_t> new_slot{3, 2, 1, 0};
  lists.renumber(new_slot, 4);
  const std::vector<std::pair<int, int>> expect{{0, 1}, {0, 3}, {1, 2}, {2, 3}};
  for (std::size_t k = 0; k < 4; ++k) CHECK(std::make_pair(lists.pairs()[k].i, lists.pairs()[k].j) == expect[k]);
  CHECK(lists.pairs()[0].state == c);  // old (2, 3)
  CHECK(lists.pairs()[2].state == b);  // old (1, 2)
  CHECK(lists.pairs()[3].state == a);  // old (0, 1)
  // The new Verlet list keeps (0, 1) and (2, 3), drops (1, 2), adds (1, 3).
  const std::vector<BallPair> found{{0, 1}, {1, 3}, {2, 3}};
  lists.carry_over(found, pool);
  REQUIRE(lists.pairs().size() == 3);
  CHECK(lists.pairs()[0].state == c);
  CHECK(lists.pairs()[1].state == -1);
  CHECK(lists.pairs()[2].state == a);
  CHECK_FALSE(pool[b].live);  // the dropped pair's contact freed
  CHECK(pool[a].live);
}

TEST_CASE("pair lists: the pairs within reach are every pair closer than contact + 2 slack or holding a contact, split by member") {
  const double r = 1e-3, slack = 2e-5, skin = 64 * slack;
  const std::vector<Vec3> x = random_bed(120, r, 11);
  NeighborList nl;
  nl.build(x, 2 * r + skin);
  ContactPool pool;
  PairLists lists(slack);
  lists.carry_over(nl.pairs(), pool);
  // A contact state on a pair far apart (it still holds one, so it is listed).
  std::size_t far = 0;
  for (std::size_t k = 0; k < lists.pairs().size(); ++k)
    if ((x[lists.pairs()[k].i] - x[lists.pairs()[k].j]).norm() > 2 * r + skin / 2) far = k;
  lists.pairs()[far].state = pool.acquire({});
  const std::vector<std::size_t> pair_split{0, lists.pairs().size() / 3, lists.pairs().size()};
  lists.list_within_reach(x, 2 * r, skin, 0, pair_split, LoopCopy::baseline);
  std::set<std::int32_t> listed;
  for (const ReachEntry& e : lists.reach()) listed.insert(e.k);
  REQUIRE(lists.reach().size() > 10);
  for (std::size_t k = 0; k < lists.pairs().size(); ++k) {
    const ContactPair& p = lists.pairs()[k];
    const double gap = (x[p.i] - x[p.j]).norm() - 2 * r;
    const bool must = gap < 2 * slack || p.state >= 0, may = gap < 2 * slack + 1e-6 * skin || p.state >= 0;
    if (must) CHECK(listed.count(static_cast<std::int32_t>(k)) == 1);
    if (!may) CHECK(listed.count(static_cast<std::int32_t>(k)) == 0);
  }
  CHECK(lists.watch_build() == false);  // no ball has moved since the build
  const auto split = lists.reach_split();
  REQUIRE(split.size() == 3);
  for (std::size_t e = 0; e < lists.reach().size(); ++e) {
    const auto k = static_cast<std::size_t>(lists.reach()[e].k);
    CHECK((e < split[1]) == (k < pair_split[1]));  // member 0's entries are those of its pairs
  }
  lists.list_within_reach(x, 2 * r, skin, 0.25 * skin * skin, {}, LoopCopy::baseline);
  CHECK(lists.watch_build());  // half the skin less the slack passed: the scan must follow the build
  CHECK(lists.reach_split().size() == 2);  // one member takes all
}

TEST_CASE("thread partition: a pair reaching a later member's ball shares it, and its entries follow pair order") {
  const std::vector<Vec3> x = random_bed(90, 1e-3, 7);
  NeighborList nl;
  nl.build(x, 2.5e-3);
  std::vector<ContactPair> pairs;
  for (const BallPair& p : nl.pairs()) pairs.push_back({p.i, p.j, -1});
  REQUIRE(pairs.size() > 50);
  ThreadPartition part;
  part.split_balls(90, 3);
  CHECK(part.members() == 3);
  CHECK(part.ball_begin(1) == 30);
  CHECK(part.ball_end(2) == 90);
  part.index_pairs(pairs);
  auto owner = [](std::int32_t b) { return b / 30; };
  std::set<std::int32_t> shared(part.shared_balls.begin(), part.shared_balls.end());
  for (const ContactPair& p : pairs)
    if (owner(p.i) != owner(p.j)) CHECK(shared.count(p.j) == 1);
  // Each shared ball's entries: one per pair that touches it, numbered in pair order.
  for (std::size_t s = 0; s < part.shared_balls.size(); ++s) {
    const std::int32_t b = part.shared_balls[s];
    std::int32_t expect = part.entry_begin[s];
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (pairs[k].i == b) CHECK(part.entry_of[2 * k] == expect++);
      if (pairs[k].j == b) CHECK(part.entry_of[2 * k + 1] == expect++);
    }
    CHECK(expect == part.entry_begin[s + 1]);
  }
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (!shared.count(pairs[k].i)) CHECK(part.entry_of[2 * k] == -1);
    if (!shared.count(pairs[k].j)) CHECK(part.entry_of[2 * k + 1] == -1);
  }
  // Member m's pairs are those whose ball i it owns; its shared balls are its own.
  const auto split = part.pair_split();
  REQUIRE(split.size() == 4);
  for (unsigned m = 0; m < 3; ++m) {
    for (std::size_t k = split[m]; k < split[m + 1]; ++k) CHECK(owner(pairs[k].i) == static_cast<std::int32_t>(m));
    for (std::size_t s = part.shared_begin(m); s < part.shared_end(m); ++s) CHECK(owner(part.shared_balls[s]) == static_cast<std::int32_t>(m));
  }
  CHECK(part.entry_force.size() == static_cast<std::size_t>(part.entry_begin.back()));
  part.split_balls(90, 1);
  CHECK(part.pair_split().empty());  // one member: no split, it takes every pair
  CHECK_THROWS_WITH_AS(part.split_balls(90, 0), doctest::Contains("at least 1"), std::invalid_argument);
}

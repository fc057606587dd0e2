// The TC model's pair memory and rule (event_driven/tc_rule.hpp, docs/enduring_contacts.md) as units.
#include "event_driven/tc_rule.hpp"

#include <doctest/doctest.h>

#include <cmath>

TEST_SUITE_BEGIN("unit/event_driven/tc_rule");

using namespace millsim::event;

TEST_CASE("the pair memory forgets the least recently met partner, not the first met") {
  PairMemory m;
  const std::int32_t wall = -1;  // the side wall, met at every step below
  CHECK(m.meet(wall, 0.5) == PairMemory::kNeverMet);
  // 40 balls pass by, one at a time, while the ball keeps meeting the wall in between: the wall
  // stays remembered (first in, first out would have dropped it after 16 new partners).
  for (int k = 0; k < 40; ++k) {
    const double t = 1.0 + k;
    CHECK(m.meet(k, t) == PairMemory::kNeverMet);
    CHECK(m.meet(wall, t + 0.5) == doctest::Approx(t - 0.5));
  }
  // The 15 balls met last are all still there; the one before them is gone.
  for (int k = 25; k < 40; ++k) CHECK(m.last(k) == doctest::Approx(1.0 + k));
  CHECK(m.last(24) == PairMemory::kNeverMet);
  // A partner met again keeps its slot and its new time makes it the most recent.
  CHECK(m.meet(25, 100.0) == doctest::Approx(26.0));
  CHECK(m.meet(-2, 101.0) == PairMemory::kNeverMet);  // evicts the oldest: ball 26 (t = 27)
  CHECK(m.last(26) == PairMemory::kNeverMet);
  CHECK(m.last(25) == doctest::Approx(100.0));
  CHECK(m.last(wall) == doctest::Approx(40.5));
}

TEST_CASE("a pair's last meeting is the later of both balls' memories, whichever ball is named first") {
  PairMemory a, b;  // balls 0 and 1
  CHECK(meet_pair(a, 0, b, 1, 1.0) == PairMemory::kNeverMet);
  for (int k = 0; k < 20; ++k) a.meet(100 + k, 2.0 + k);  // ball 0 meets 20 others and forgets ball 1
  CHECK(a.last(1) == PairMemory::kNeverMet);
  CHECK(b.last(0) == doctest::Approx(1.0));
  PairMemory a2 = a, b2 = b;
  CHECK(meet_pair(a, 0, b, 1, 30.0) == doctest::Approx(1.0));    // ball 1 still knows: the pair met at t = 1
  CHECK(meet_pair(b2, 1, a2, 0, 30.0) == doctest::Approx(1.0));  // named the other way round: the same
  CHECK(a.last(1) == doctest::Approx(30.0));
  CHECK(b.last(0) == doctest::Approx(30.0));
}

TEST_CASE("the pair rule: guard, enduring contact, and TC off") {
  const double t_contact = 1e-5, window = 10 * t_contact, guard = 0.03 * t_contact;
  auto rule = [&](double since_pair, double since_any) { return pair_rule({since_pair, since_any, window, guard}); };
  CHECK(rule(INFINITY, INFINITY) == TcChange::none);                   // first meeting: an impact
  CHECK(rule(5 * t_contact, 5 * t_contact) == TcChange::elastic);      // chatter within the window
  CHECK(rule(11 * t_contact, 11 * t_contact) == TcChange::none);       // after the window: an impact
  CHECK(rule(11 * t_contact, 0.5 * t_contact) == TcChange::none);      // a new pair, however busy the balls
  CHECK(rule(5 * t_contact, 0.02 * t_contact) == TcChange::elastic_smooth);  // the guard
  CHECK(rule(INFINITY, 0.02 * t_contact) == TcChange::elastic_smooth);       // the guard, for a new pair too
  CHECK(rule(5 * t_contact, 0.04 * t_contact) == TcChange::elastic);
  // The guard is a fraction of the contact duration, not of the window: a ten times longer
  // window leaves it where it is (before, it was 0.03 x the window: 0.3 contact durations at tc 10).
  CHECK(pair_rule({5 * t_contact, 0.04 * t_contact, 100 * t_contact, guard}) == TcChange::elastic);
  CHECK(pair_rule({0, 0, 0.0, guard}) == TcChange::none);  // TC off
  CHECK(ball_rule({INFINITY, 0.5 * window, window, guard}) == TcChange::elastic_smooth);
  CHECK(ball_rule({INFINITY, 1.5 * window, window, guard}) == TcChange::none);
}

TEST_CASE("the pair rule never keeps a real impact elastic: a return at v_real or faster is an impact") {
  const double t_contact = 1e-5, window = 10 * t_contact, guard = 0.03 * t_contact, v_real = 0.05;
  auto rule = [&](double since_pair, double since_any, double approach) {
    return pair_rule({since_pair, since_any, window, guard, approach, v_real});
  };
  CHECK(rule(5 * t_contact, 5 * t_contact, 0.049) == TcChange::elastic);  // chatter below v_real: the contact going on
  CHECK(rule(5 * t_contact, 5 * t_contact, 0.05) == TcChange::none);      // a return at v_real: a real impact
  CHECK(rule(0.5 * t_contact, 0.5 * t_contact, 3.0) == TcChange::none);   // however soon it comes back
  CHECK(rule(11 * t_contact, 11 * t_contact, 0.001) == TcChange::none);   // after the window, slow or not
  CHECK(rule(5 * t_contact, 0.02 * t_contact, 3.0) == TcChange::elastic_smooth);  // the guard still comes first
  // Without a real-impact speed (the default input) every return within the window is elastic.
  CHECK(pair_rule({5 * t_contact, 5 * t_contact, window, guard, 3.0}) == TcChange::elastic);
}

TEST_CASE("the pair rule with no window (the default): below v_real the contact going on, whenever it comes") {
  const double t_contact = 1e-5, guard = 0.03 * t_contact, v_real = 0.05;
  auto rule = [&](double since_pair, double since_any, double approach) {
    return pair_rule({since_pair, since_any, INFINITY, guard, approach, v_real});
  };
  CHECK(rule(1e3 * t_contact, 1e3 * t_contact, 0.049) == TcChange::elastic);  // long after the last meeting
  CHECK(rule(INFINITY, INFINITY, 0.001) == TcChange::elastic);                 // a pair never met (no memory kept)
  CHECK(rule(INFINITY, INFINITY, 0.05) == TcChange::none);                     // at v_real: a real impact
  CHECK(rule(0.5 * t_contact, 0.5 * t_contact, 3.0) == TcChange::none);        // however soon it comes back
  CHECK(rule(INFINITY, 0.02 * t_contact, 3.0) == TcChange::elastic_smooth);    // the guard still comes first
}

TEST_SUITE_END();

// The event engine's scheduler (docs/model.md §5.4): after every replacement its top is the
// earliest pending event, the lowest ball first among equal times, against a scan of every
// ball's event; a checkpoint's events restore a queue that pops the same sequence.
#include "event_driven/scheduler.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

TEST_SUITE_BEGIN("unit/event_driven/scheduler");

using namespace millsim::event;

namespace {

/// The earliest (time, ball) by a plain scan: what top() must be.
std::uint32_t earliest(const std::vector<Event>& e) {
  std::uint32_t best = 0;
  for (std::uint32_t i = 1; i < e.size(); ++i)
    if (e[i].t < e[best].t || (e[i].t == e[best].t && i < best)) best = i;
  return best;
}

/// A random event for ball i at a time on a coarse lattice (ties are common) or never.
Event random_event(std::mt19937_64& rng, std::uint32_t i) {
  std::uniform_int_distribution<int> slot(0, 40);
  const int k = slot(rng);
  return Event{k == 40 ? kNever : 1e-6 * k, i, static_cast<EventType>(k % 4), k, static_cast<std::uint64_t>(k)};
}

}  // namespace

TEST_CASE("the top is the earliest event after every replacement, ties to the lowest ball") {
  for (std::uint32_t n : {1u, 2u, 5u, 17u, 924u}) {
    CAPTURE(n);
    std::mt19937_64 rng(n);
    Scheduler s;
    s.reset(n);
    std::vector<Event> mirror(n);
    for (std::uint32_t i = 0; i < n; ++i) mirror[i].ball = i;
    CHECK(s.top().ball == 0);  // every ball at "never": the lowest first
    int wrong = 0;
    std::uniform_int_distribution<std::uint32_t> ball(0, n - 1);
    for (int step = 0; step < 20000; ++step) {
      // mostly the top ball (an event handled), else any ball (a partner re-predicted)
      const std::uint32_t i = step % 3 ? s.top().ball : ball(rng);
      const Event e = random_event(rng, i);
      s.push(e);
      mirror[i] = e;
      const std::uint32_t want = earliest(mirror);
      wrong += s.top().ball != want || s.top().t != mirror[want].t || s.top().partner != mirror[want].partner;
    }
    CHECK(wrong == 0);
    for (std::uint32_t i = 0; i < n; ++i) CHECK(s.events()[i].t == mirror[i].t);
  }
}

TEST_CASE("a queue restored from its events pops the same sequence") {
  constexpr std::uint32_t n = 300;
  std::mt19937_64 rng(7);
  Scheduler a;
  a.reset(n);
  for (int step = 0; step < 5000; ++step) {
    const std::uint32_t i = static_cast<std::uint32_t>(rng() % n);
    a.push(random_event(rng, i));
  }
  Scheduler b;
  b.reset(n);
  b.restore(a.events(), n);
  // Pop by pushing each top to a later time, in both queues.
  int differ = 0;
  for (int step = 0; step < 3000; ++step) {
    differ += a.top().ball != b.top().ball || a.top().t != b.top().t;
    Event later = a.top();
    later.t += 1e-5 * (1 + step % 7);
    a.push(later);
    b.push(later);
  }
  CHECK(differ == 0);
}

TEST_CASE("a damaged checkpoint queue is refused with a message") {
  Scheduler s;
  s.reset(3);
  std::vector<Event> e = s.events();
  e.pop_back();
  CHECK_THROWS_WITH(s.restore(e, 3), doctest::Contains("wrong size"));
  e = s.events();
  e[1].ball = 2;
  CHECK_THROWS_WITH(s.restore(e, 3), doctest::Contains("out of range"));
  e = s.events();
  e[0].type = EventType::ball_ball, e[0].partner = 3;
  CHECK_THROWS_WITH(s.restore(e, 3), doctest::Contains("out of range"));
}

TEST_CASE("an event at time NaN is refused, and the queue keeps its order") {
  Scheduler s;
  s.reset(4);
  s.push(Event{2e-6, 1, EventType::wall, 0, 0});
  s.push(Event{1e-6, 3, EventType::wall, 0, 0});
  CHECK_THROWS_WITH(s.push(Event{std::nan(""), 3, EventType::wall, 0, 0}), doctest::Contains("ball 3 an event at time NaN"));
  CHECK(s.top().ball == 3);
  CHECK(s.top().t == 1e-6);
}

TEST_SUITE_END();

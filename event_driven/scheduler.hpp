#pragma once
// The event engine's scheduler (docs/model.md §5.4): one pending event per ball, earliest first.
// An event is replaced, never removed: a ball that collides gets a new prediction, and an event
// whose partner moved on in the meantime is dropped when it reaches the top (lazy invalidation,
// by the partner's event counter, as in DynamO).
//
// The queue is an indexed 4-ary heap in one flat array of (time, ball) keys, with each ball's
// place in it and its event kept per ball (DynamO's "sorter" part). It was a Boost.Heap
// d_ary_heap (mutable): that one keeps its values in a std::list and its heap of list
// iterators, so every comparison of a sift loaded a list node; its sifts were a tenth of an
// event run, measured with perf on the 924-ball cell. Each ball has one entry, so the
// keys (t, ball) are distinct, the order is total and the pops are those of any correct heap:
// the same events in the same order as the Boost.Heap gave, bit for bit.
#include "event_driven/predict.hpp"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace millsim::event {

enum class EventType : std::uint8_t { ball_ball = 0, wall = 1, cell = 2, recheck = 3, none = 4 };

struct Event {
  double t = kNever;
  std::uint32_t ball = 0;
  EventType type = EventType::none;
  std::int32_t partner = -1;          ///< ball j, wall id, or cell move (axis * 2 + (dir > 0))
  std::uint64_t partner_count = 0;    ///< partner's event counter when predicted (lazy invalidation)
};

class Scheduler {
 public:
  /// n balls, each with no event yet.
  void reset(std::uint32_t n) {
    event_.assign(n, Event{});
    heap_.resize(n);
    place_.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) event_[i].ball = i, heap_[i] = {kNever, i}, place_[i] = i;
  }
  /// Replaces ball e.ball's pending event with e. A NaN time (a defect upstream) would break the
  /// heap's order without a trace, so it is refused.
  void push(const Event& e) {
    if (std::isnan(e.t)) refuse_nan(e.ball);
    const std::uint32_t i = e.ball;
    const double before = event_[i].t;
    event_[i] = e;
    const std::uint32_t k = place_[i];
    heap_[k].t = e.t;
    if (e.t < before) sift_up(k);
    else if (e.t > before) sift_down(k);
  }
  /// Lazy invalidation: a ball-ball event is stale when its partner's event counter moved on
  /// since the prediction (the partner collided with someone else first).
  static bool stale(const Event& e, std::uint64_t partner_count_now) { return partner_count_now != e.partner_count; }
  /// The earliest pending event (the first ball of equal times).
  const Event& top() const { return event_[heap_[0].ball]; }
  bool empty() const { return heap_.empty(); }
  /// Checkpoint: each ball's pending event. The order (time, ball) is total, so a heap built
  /// from them gives the same pops as the old one.
  const std::vector<Event>& events() const { return event_; }
  void restore(const std::vector<Event>& events, std::uint32_t balls) {
    if (events.size() != event_.size()) throw std::runtime_error("checkpoint state: the event queue has the wrong size (damaged file)");
    for (std::uint32_t i = 0; i < events.size(); ++i) {
      const Event& e = events[i];
      if (e.ball != i || e.type > EventType::none ||
          (e.type == EventType::ball_ball && (e.partner < 0 || e.partner >= static_cast<std::int32_t>(balls))))
        throw std::runtime_error("checkpoint state: an event in the queue is out of range (damaged file)");
    }
    reset(static_cast<std::uint32_t>(events.size()));
    for (const Event& e : events) push(e);
  }

 private:
  struct Key {
    double t;
    std::uint32_t ball;
  };
  [[noreturn, gnu::cold, gnu::noinline]] static void refuse_nan(std::uint32_t ball) {
    throw std::logic_error("event engine: a prediction gave ball " + std::to_string(ball) + " an event at time NaN");
  }
  /// a pops before b: the earlier time, then the lower ball (docs/model.md §5.4's tie rule).
  static bool before(const Key& a, const Key& b) { return a.t < b.t || (a.t == b.t && a.ball < b.ball); }
  void sift_up(std::uint32_t k) {
    const Key x = heap_[k];
    while (k > 0) {
      const std::uint32_t parent = (k - 1) / 4;
      if (!before(x, heap_[parent])) break;
      heap_[k] = heap_[parent];
      place_[heap_[k].ball] = k;
      k = parent;
    }
    heap_[k] = x;
    place_[x.ball] = k;
  }
  void sift_down(std::uint32_t k) {
    const Key x = heap_[k];
    const auto n = static_cast<std::uint32_t>(heap_.size());
    for (;;) {
      const std::uint32_t first = 4 * k + 1;
      if (first >= n) break;
      std::uint32_t best = first;
      if (first + 4 <= n) {
        // the earliest of four as two pairs, then their winners: a shorter chain than a scan
        const Key* c = heap_.data() + first;
        const std::uint32_t a = before(c[1], c[0]) ? 1 : 0, b = before(c[3], c[2]) ? 3 : 2;
        best += before(c[b], c[a]) ? b : a;
      } else {
        for (std::uint32_t c = first + 1; c < n; ++c)
          if (before(heap_[c], heap_[best])) best = c;
      }
      if (!before(heap_[best], x)) break;
      heap_[k] = heap_[best];
      place_[heap_[k].ball] = k;
      k = best;
    }
    heap_[k] = x;
    place_[x.ball] = k;
  }

  std::vector<Event> event_;          ///< per ball: its pending event
  std::vector<Key> heap_;             ///< the 4-ary heap of (time, ball), earliest at 0
  std::vector<std::uint32_t> place_;  ///< per ball: its key's index in heap_
};

}  // namespace millsim::event

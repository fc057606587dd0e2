#pragma once
// The event engine's scheduler (docs/model.md §5.4): one pending event per ball, earliest first.
// An event is replaced, never removed: a ball that collides gets a new prediction, and an event
// whose partner moved on in the meantime is dropped when it reaches the top (lazy invalidation,
// by the partner's event counter, as in DynamO).
//
// The queue is Boost.Heap's mutable 4-ary heap of (time, ball) keys, each ball's handle kept
// beside its event (DynamO's "sorter" part). An indexed heap in flat arrays was measured against
// it on the 924-ball run from rest: the same events bit for bit and within 1 % of its time
// (docs/model.md §5.4), so the library stands. Each ball has one entry, so the keys (t, ball)
// are distinct, the order is total and the pops are those of any correct heap.
#include "event_driven/predict.hpp"

#include <boost/heap/d_ary_heap.hpp>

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
    heap_.clear();
    event_.assign(n, Event{});
    handle_.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) event_[i].ball = i, handle_[i] = heap_.push({kNever, i});
  }
  /// Replaces ball e.ball's pending event with e. A NaN time (a defect upstream) would break the
  /// heap's order without a trace, so it is refused.
  void push(const Event& e) {
    if (std::isnan(e.t)) refuse_nan(e.ball);
    const std::uint32_t i = e.ball;
    const double before = event_[i].t;
    event_[i] = e;
    if (e.t < before) heap_.increase(handle_[i], {e.t, i});  // earlier pops first: "increase" in the heap's order
    else if (e.t > before) heap_.decrease(handle_[i], {e.t, i});
  }
  /// Lazy invalidation: a ball-ball event is stale when its partner's event counter moved on
  /// since the prediction (the partner collided with someone else first).
  static bool stale(const Event& e, std::uint64_t partner_count_now) { return partner_count_now != e.partner_count; }
  /// The earliest pending event (the first ball of equal times).
  const Event& top() const { return event_[heap_.top().ball]; }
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
  /// The heap's "less" (Boost.Heap keeps the greatest on top): a pops after b, the later time
  /// and then the higher ball (docs/model.md §5.4's tie rule).
  struct Later {
    bool operator()(const Key& a, const Key& b) const { return b.t < a.t || (a.t == b.t && b.ball < a.ball); }
  };
  using Heap = boost::heap::d_ary_heap<Key, boost::heap::arity<4>, boost::heap::mutable_<true>, boost::heap::compare<Later>>;
  std::vector<Event> event_;              ///< per ball: its pending event
  Heap heap_;                             ///< (time, ball), earliest on top
  std::vector<Heap::handle_type> handle_;  ///< per ball: its key in heap_
};

}  // namespace millsim::event

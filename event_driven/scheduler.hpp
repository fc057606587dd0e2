#pragma once
// The event engine's scheduler (docs/model.md §5.4): one pending event per ball in a Boost.Heap
// (4-ary, mutable), earliest first. An event is replaced, never removed: a ball that collides
// gets a new prediction, and an event whose partner moved on in the meantime is dropped when
// it reaches the top (lazy invalidation, by the partner's event counter, as in DynamO).
#include "event_driven/predict.hpp"

#include <boost/heap/d_ary_heap.hpp>

#include <cstdint>
#include <stdexcept>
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

/// Earliest first; exact ties broken by ball id, then type (deterministic, docs/model.md §5.4).
struct EventLater {
  bool operator()(const Event& a, const Event& b) const {
    if (a.t != b.t) return a.t > b.t;
    if (a.ball != b.ball) return a.ball > b.ball;
    return a.type > b.type;
  }
};

class Scheduler {
 public:
  /// n balls, each with no event yet.
  void reset(std::uint32_t n) {
    heap_.clear();
    handle_.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) handle_[i] = heap_.push(Event{kNever, i, EventType::none, -1, 0});
  }
  /// Replaces ball e.ball's pending event with e.
  void push(const Event& e) { heap_.update(handle_[e.ball], e); }
  /// Lazy invalidation: a ball-ball event is stale when its partner's event counter moved on
  /// since the prediction (the partner collided with someone else first).
  static bool stale(const Event& e, std::uint64_t partner_count_now) { return partner_count_now != e.partner_count; }
  /// The earliest pending event.
  const Event& top() const { return heap_.top(); }
  bool empty() const { return heap_.empty(); }
  /// Checkpoint: each ball's pending event. The order (time, ball, type) is total, so pushing
  /// them into a new heap gives the same pops as the old heap.
  std::vector<Event> events() const {
    std::vector<Event> e(handle_.size());
    for (std::size_t i = 0; i < handle_.size(); ++i) e[i] = *handle_[i];
    return e;
  }
  void restore(const std::vector<Event>& events, std::uint32_t balls) {
    if (events.size() != handle_.size()) throw std::runtime_error("checkpoint state: the event queue has the wrong size (damaged file)");
    heap_.clear();
    for (std::uint32_t i = 0; i < events.size(); ++i) {
      const Event& e = events[i];
      if (e.ball != i || e.type > EventType::none ||
          (e.type == EventType::ball_ball && (e.partner < 0 || e.partner >= static_cast<std::int32_t>(balls))))
        throw std::runtime_error("checkpoint state: an event in the queue is out of range (damaged file)");
      handle_[i] = heap_.push(e);
    }
  }

 private:
  using Heap = boost::heap::d_ary_heap<Event, boost::heap::arity<4>, boost::heap::mutable_<true>, boost::heap::compare<EventLater>>;
  Heap heap_;
  std::vector<Heap::handle_type> handle_;
};

}  // namespace millsim::event

#pragma once
// A fixed team of threads for the soft engine's step stages (when threads pay: docs/performance.md, "Threads").
// The caller is member 0, the team's own threads are members 1..n-1; run(f) calls f(k) on every
// member k and returns when all are done. A stage lasts microseconds and a wake-up through the
// kernel costs tens of them, so members spin between stages (with the CPU's pause hint) and only
// then block (C++20 atomic wait), which keeps an idle team off the cores between advance_to
// calls. No allocation per stage; an exception thrown by any member is rethrown by run() once
// every member has finished the stage.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace millsim::soft {

class WorkerTeam {
 public:
  /// members >= 1 (1: run(f) is a plain call of f(0) and no thread is started).
  explicit WorkerTeam(unsigned members)
      : members_(members < 1 ? 1 : members),
        // More members than cores: a spinning member holds the core another needs, so block at
        // once. Else spin up to ~1 ms: on a virtual machine whose host takes a core away for a
        // while (steal), a member that slept after a short spin needed a system call and a
        // wake-up per stage (5000 balls, 2 threads: 21-24 s with 2000 pauses, 6.5-9.5 s with 50000).
        spin_limit_(members_ <= std::max(1u, std::thread::hardware_concurrency()) ? 50000u : 0u) {
    for (unsigned k = 1; k < members_; ++k) threads_.emplace_back([this, k] { work(k); });
  }
  ~WorkerTeam() {
    stop_.store(true, std::memory_order_relaxed);
    generation_.fetch_add(1);
    generation_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  WorkerTeam(const WorkerTeam&) = delete;
  WorkerTeam& operator=(const WorkerTeam&) = delete;

  unsigned size() const { return members_; }

  /// Calls f(k) for k = 0..size()-1, k = 0 on the calling thread; returns when all have returned.
  template <class F>
  void run(F& f) {
    if (members_ == 1) {
      f(0u);
      return;
    }
    task_ = [](void* fn, unsigned k) { (*static_cast<F*>(fn))(k); };
    context_ = &f;
    pending_.store(members_ - 1, std::memory_order_relaxed);
    // A notify is a system call (microseconds, as long as a stage): only when a member sleeps.
    // Sequentially consistent on both sides: either the sleeper counted here is woken, or its
    // wait sees the new generation and does not sleep.
    generation_.fetch_add(1);
    if (sleepers_.load() > 0) generation_.notify_all();
    call(0);
    unsigned spins = 0;
    for (unsigned left; (left = pending_.load(std::memory_order_acquire)) != 0;) {
      if (++spins < spin_limit_) {
        pause();
      } else {
        main_sleeps_.store(true);
        pending_.wait(left);
        main_sleeps_.store(false);
      }
    }
    if (error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }

 private:
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  void call(unsigned k) {
    try {
      task_(context_, k);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
  }
  void work(unsigned k) {
    std::uint64_t seen = 0;
    for (;;) {
      std::uint64_t g;
      for (unsigned spins = 0; (g = generation_.load(std::memory_order_acquire)) == seen;) {
        if (++spins < spin_limit_) {
          pause();
        } else {  // idle between stages: block
          sleepers_.fetch_add(1);
          generation_.wait(seen);
          sleepers_.fetch_sub(1);
        }
      }
      seen = g;
      if (stop_.load(std::memory_order_relaxed)) return;
      call(k);
      if (pending_.fetch_sub(1) == 1 && main_sleeps_.load()) pending_.notify_one();  // the last one wakes member 0
    }
  }

  unsigned members_;
  unsigned spin_limit_;  ///< pauses before a waiting member blocks
  std::vector<std::thread> threads_;
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<unsigned> pending_{0};
  std::atomic<bool> stop_{false};
  std::atomic<unsigned> sleepers_{0};  ///< members blocked in generation_.wait
  std::atomic<bool> main_sleeps_{false};
  void (*task_)(void*, unsigned) = nullptr;
  void* context_ = nullptr;
  std::mutex error_mutex_;
  std::exception_ptr error_;
};

}  // namespace millsim::soft

#pragma once
// The fixed-rate loop of clock: realtime (DESIGN.md section 10.3).
//
// Every node's loop ticks on one grid of CLOCK_MONOTONIC (std::chrono::steady_clock): the
// ticks are epoch + m period + phase for whole m. The epoch is common to every process of a
// run (uvms-compose hands it down as UVMS_EPOCH_NS; without it, 0, which is still one grid
// for every process on the host), so loops in separate processes keep a fixed phase to each
// other: the plant ticks at phase 0, the observer and the controller a little later.
//
// Deadlines are absolute (next += period): a late wake-up does not shift the later ticks.
// The loop sleeps with clock_nanosleep(TIMER_ABSTIME) and never spins (a spinning SCHED_FIFO
// thread would trip the kernel's real-time throttling). It counts what ros2_control's
// controller manager counts: wake-ups later than one period (cyclictest's "over 1 ms" at
// 1 kHz) and overruns (the period's work ended after the next tick).

#include <chrono>
#include <cstdint>

namespace uvms::node {

struct RateLoopOptions {
  std::chrono::nanoseconds period{1'000'000};
  std::chrono::nanoseconds phase{0};  ///< this loop's ticks after the grid's, [0, period)
  std::int64_t epoch_ns = 0;          ///< the grid's origin, CLOCK_MONOTONIC ns
  /// How long after its tick the loop waits for the period's input (take_input).
  std::chrono::nanoseconds input_wait{0};
  /// Further behind than this many periods, the loop skips to the next tick (counted) rather
  /// than run the missed periods back to back.
  int max_behind_periods = 10;
};

struct RateLoopStats {
  std::uint64_t ticks = 0;          ///< periods run
  std::uint64_t late_wakeups = 0;   ///< woke more than one period after the tick
  std::uint64_t overruns = 0;       ///< the period's work ended after the next tick
  std::uint64_t skipped_ticks = 0;  ///< ticks dropped to resynchronise
  std::int64_t max_wake_ns = 0;     ///< the latest wake-up after its tick
};

/// UVMS_EPOCH_NS from the environment (set by uvms-compose), else 0.
std::int64_t epoch_from_environment();

class RateLoop {
 public:
  using Clock = std::chrono::steady_clock;

  /// Throws std::invalid_argument for a non-positive period or a phase outside [0, period).
  explicit RateLoop(const RateLoopOptions& options);

  /// The first tick of this loop's grid at or after t.
  Clock::time_point tick_at_or_after(Clock::time_point t) const;
  /// The first tick becomes the first one at or after `now`.
  void start(Clock::time_point now);
  /// Sleeps until the current period's tick (at once if it has passed) and returns how late
  /// it woke (counted in stats()).
  std::chrono::nanoseconds sleep_to_tick();
  /// Counts a wake-up `late` after the tick (sleep_to_tick does; for callers that wait
  /// otherwise).
  void count_wakeup(std::chrono::nanoseconds late);
  Clock::time_point tick() const { return tick_; }
  /// The period's input: take() (true once something new came) until it succeeds, between
  /// wait(timeout) calls (false: shutdown), until input_wait after the tick. Returns whether
  /// it came.
  template <class Take, class Wait>
  bool take_input(Take take, Wait wait) const {
    const auto deadline = tick_ + options_.input_wait;
    while (!take()) {
      const auto now = Clock::now();
      if (now >= deadline || !wait(deadline - now)) return false;
    }
    return true;
  }
  /// Ends the period whose work finished at `done`: counts an overrun if done is past the
  /// next tick, and moves to the next tick, or, more than max_behind_periods behind, to the
  /// first tick after done (the ticks in between are counted as skipped).
  void end_period(Clock::time_point done);
  const RateLoopStats& stats() const { return stats_; }

 private:
  RateLoopOptions options_;
  Clock::time_point tick_{};
  RateLoopStats stats_{};
};

}  // namespace uvms::node

// The realtime loop's grid (node/rate_loop.hpp): ticks at epoch + m period + phase, absolute
// deadlines (a late period does not shift the later ticks), overruns and resynchronisation.
#include "node/rate_loop.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <stdexcept>

namespace un = uvms::node;
using namespace std::chrono_literals;
using Clock = un::RateLoop::Clock;

namespace {
Clock::time_point at(std::int64_t ns) { return Clock::time_point(std::chrono::nanoseconds(ns)); }
std::int64_t ns(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}
}  // namespace

TEST(RateLoop, TicksLieOnTheCommonGridAtTheLoopsPhase) {
  // Two loops of two processes with the same epoch: the controller's ticks are always its
  // phase after the plant's, whenever each of them started.
  const un::RateLoop plant({.period = 1ms, .phase = 0ns, .epoch_ns = 5'000'123});
  const un::RateLoop controller({.period = 1ms, .phase = 100us, .epoch_ns = 5'000'123});
  for (const std::int64_t t : {5'000'123LL, 5'000'124LL, 7'654'321LL, 123'456'789'000LL}) {
    const auto p = plant.tick_at_or_after(at(t));
    const auto c = controller.tick_at_or_after(at(t));
    EXPECT_GE(ns(p), t);
    EXPECT_LT(ns(p) - t, 1'000'000);
    EXPECT_EQ((ns(p) - 5'000'123) % 1'000'000, 0);
    EXPECT_EQ((ns(c) - 5'000'123 - 100'000) % 1'000'000, 0);
    EXPECT_GE(ns(c), t);
  }
  // Exactly on a tick: that tick. Before the epoch: still the grid.
  EXPECT_EQ(ns(plant.tick_at_or_after(at(6'000'123))), 6'000'123);
  EXPECT_EQ(ns(plant.tick_at_or_after(at(1'000'000))), 1'000'123);
}

TEST(RateLoop, DeadlinesAreAbsoluteAndOverrunsAreCounted) {
  un::RateLoop loop({.period = 1ms, .phase = 0ns, .epoch_ns = 0});
  loop.start(at(10'000'000));
  EXPECT_EQ(ns(loop.tick()), 10'000'000);
  // A period whose work ends within the period: the next tick is one period on.
  loop.end_period(at(10'400'000));
  EXPECT_EQ(ns(loop.tick()), 11'000'000);
  EXPECT_EQ(loop.stats().overruns, 0u);
  // An overrun of 2.5 periods: counted, and the next tick is still on the grid, one period
  // on (the late periods run back to back and catch up; the deadlines do not slide).
  loop.end_period(at(13'500'000));
  EXPECT_EQ(loop.stats().overruns, 1u);
  EXPECT_EQ(ns(loop.tick()), 12'000'000);
  EXPECT_EQ(loop.stats().skipped_ticks, 0u);
  // Far behind (more than max_behind_periods): skip to the first tick after the end.
  loop.end_period(at(40'200'000));
  EXPECT_EQ(loop.stats().overruns, 2u);
  EXPECT_EQ(ns(loop.tick()), 41'000'000);
  EXPECT_EQ(loop.stats().skipped_ticks, 41u - 13u);
}

TEST(RateLoop, SleepsToTheAbsoluteTickAndCountsLateWakeups) {
  un::RateLoop loop({.period = 2ms, .phase = 0ns, .epoch_ns = 0});
  loop.start(Clock::now());
  for (int i = 0; i < 5; ++i) {
    const auto tick = loop.tick();
    const auto late = loop.sleep_to_tick();
    EXPECT_GE(Clock::now(), tick);  // never before the tick
    EXPECT_GE(late.count(), 0);
    loop.end_period(Clock::now());
  }
  EXPECT_EQ(loop.stats().ticks, 5u);
  // A wake-up more than a period late is counted; one within the period is not.
  loop.count_wakeup(3ms);
  loop.count_wakeup(1ms);
  EXPECT_GE(loop.stats().late_wakeups, 1u);
  EXPECT_GE(loop.stats().max_wake_ns, 3'000'000);
}

TEST(RateLoop, RejectsABadPeriodOrPhaseAndABadEpoch) {
  EXPECT_THROW(un::RateLoop({.period = 0ns}), std::invalid_argument);
  EXPECT_THROW(un::RateLoop({.period = 1ms, .phase = 1ms}), std::invalid_argument);
  EXPECT_THROW(un::RateLoop({.period = 1ms, .phase = -1ns}), std::invalid_argument);
  ::setenv("UVMS_EPOCH_NS", "12x", 1);
  EXPECT_THROW(un::epoch_from_environment(), std::invalid_argument);
  ::setenv("UVMS_EPOCH_NS", "42", 1);
  EXPECT_EQ(un::epoch_from_environment(), 42);
  ::unsetenv("UVMS_EPOCH_NS");
  EXPECT_EQ(un::epoch_from_environment(), 0);
}

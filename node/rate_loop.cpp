#include "node/rate_loop.hpp"

#include <time.h>

#include <cerrno>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace uvms::node {

std::int64_t epoch_from_environment() {
  const char* e = std::getenv("UVMS_EPOCH_NS");
  if (e == nullptr || *e == '\0') return 0;
  char* end = nullptr;
  const long long v = std::strtoll(e, &end, 10);
  if (end == e || *end != '\0' || v < 0) {
    throw std::invalid_argument(std::string("UVMS_EPOCH_NS='") + e +
                                "' is not a CLOCK_MONOTONIC time in ns");
  }
  return v;
}

RateLoop::RateLoop(const RateLoopOptions& options) : options_(options) {
  if (options_.period.count() <= 0) {
    throw std::invalid_argument("the loop period must be positive");
  }
  if (options_.phase.count() < 0 || options_.phase >= options_.period) {
    throw std::invalid_argument("the loop phase (" + std::to_string(options_.phase.count()) +
                                " ns) must lie in [0, period = " +
                                std::to_string(options_.period.count()) + " ns)");
  }
}

RateLoop::Clock::time_point RateLoop::tick_at_or_after(Clock::time_point t) const {
  const std::int64_t p = options_.period.count();
  const std::int64_t origin = options_.epoch_ns + options_.phase.count();
  const std::int64_t since = t.time_since_epoch().count() - origin;
  // ceil(since / p), also for since < 0
  std::int64_t m = since / p;
  if (m * p < since) ++m;
  return Clock::time_point(Clock::duration(origin + m * p));
}

void RateLoop::start(Clock::time_point now) { tick_ = tick_at_or_after(now); }

std::chrono::nanoseconds RateLoop::sleep_to_tick() {
  const std::int64_t ns = tick_.time_since_epoch().count();
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  // steady_clock is CLOCK_MONOTONIC (libstdc++).
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  const auto late = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - tick_);
  count_wakeup(late);
  return late;
}

void RateLoop::count_wakeup(std::chrono::nanoseconds late) {
  ++stats_.ticks;
  if (late > options_.period) ++stats_.late_wakeups;
  if (late.count() > stats_.max_wake_ns) stats_.max_wake_ns = late.count();
}

void RateLoop::end_period(Clock::time_point done) {
  const auto next = tick_ + options_.period;
  if (done > next) ++stats_.overruns;
  if (done > next + options_.max_behind_periods * options_.period) {
    const auto resumed = tick_at_or_after(done);
    stats_.skipped_ticks +=
        static_cast<std::uint64_t>((resumed - next) / options_.period);
    tick_ = resumed;
    return;
  }
  tick_ = next;
}

}  // namespace uvms::node

#pragma once
// The uvms/health heartbeat every node publishes: every `period` (node::health_period: a
// quarter of dds.liveness_timeout_s) and at once on a state change, from its own thread, so a node busy in a long computation (an optimiser mid-solve) still shows
// as alive.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "dds/endpoint.hpp"

namespace uvms::node {

using dds::Participant;
using dds::WaitResult;
using dds::Writer;

class HealthPublisher {
 public:
  HealthPublisher(Participant& p, std::uint32_t vehicle, const std::string& node,
                  std::chrono::milliseconds period = std::chrono::milliseconds(1000));
  /// Publishes NODE_STOPPING and stops the thread.
  ~HealthPublisher();
  HealthPublisher(const HealthPublisher&) = delete;
  HealthPublisher& operator=(const HealthPublisher&) = delete;

  /// Changes the state (published at once if it differs) and the text.
  void set_state(uvms::NodeState state, const std::string& text = {});
  uvms::NodeState state() const { return state_; }
  /// Waits (wall clock) until at least n health readers are matched, or timeout.
  bool wait_for_readers(std::size_t n, std::chrono::nanoseconds timeout) {
    return writer_.wait_for_readers(n, timeout) == WaitResult::kReady;
  }
  /// Latest simulated time and state seq the node worked on (for progress displays).
  void set_progress(std::int64_t t_ns, std::uint64_t state_seq) {
    t_ns_ = t_ns;
    state_seq_ = state_seq;
  }

  std::atomic<std::uint64_t> deadline_misses{0};
  std::atomic<std::uint64_t> rejected_samples{0};
  std::atomic<std::uint64_t> stale_inputs{0};
  std::atomic<std::uint64_t> backlog{0};

 private:
  void fill();  ///< the next sample from the state, under m_
  void run();

  Writer<uvms::Health> writer_;
  uvms::Health sample_;  ///< the health thread's only
  std::chrono::milliseconds period_;
  std::atomic<uvms::NodeState> state_{uvms::NODE_STARTING};
  std::atomic<std::int64_t> t_ns_{0};
  std::atomic<std::uint64_t> state_seq_{0};
  std::mutex m_;
  std::condition_variable cv_;
  std::string text_;
  bool changed_ = true;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace uvms::node

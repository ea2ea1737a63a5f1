#include "node/health.hpp"

#include <unistd.h>

namespace uvms::node {

HealthPublisher::HealthPublisher(Participant& p, std::uint32_t vehicle, const std::string& node,
                                 std::chrono::milliseconds period)
    : writer_(p, dds::topics::kHealth), period_(period) {
  sample_.vehicle(vehicle);
  sample_.node(node.substr(0, uvms::kNodeNameSize - 1));
  sample_.pid(static_cast<std::int32_t>(getpid()));
  thread_ = std::thread([this] { run(); });
}

HealthPublisher::~HealthPublisher() {
  set_state(uvms::NODE_STOPPING);
  {
    std::lock_guard lk(m_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
  // Let late readers (uvms-compose) see the last word; bounded, never blocks shutdown long.
  writer_.wait_for_acknowledgments(std::chrono::milliseconds(200));
}

void HealthPublisher::set_state(uvms::NodeState state, const std::string& text) {
  {
    std::lock_guard lk(m_);
    if (state_ == state && text == text_) return;
    state_ = state;
    text_ = text;
    changed_ = true;
  }
  cv_.notify_all();
}

void HealthPublisher::fill() {
  sample_.seq(sample_.seq() + 1);
  sample_.state_seq(state_seq_);
  sample_.t_ns(t_ns_);
  sample_.node_state(state_);
  sample_.deadline_misses(deadline_misses);
  sample_.rejected_samples(rejected_samples);
  sample_.stale_inputs(stale_inputs);
  sample_.backlog(backlog);
  sample_.text(text_.substr(0, uvms::kHealthTextSize - 1));
}

void HealthPublisher::run() {
  std::unique_lock lk(m_);
  for (;;) {
    fill();
    changed_ = false;
    const bool stop = stop_;
    // The write happens without the lock: a loop's set_state() (a 1 kHz thread, when its input
    // is late) must never wait on a DDS write, which a reliable writer may block for its
    // max_blocking_time (100 ms).
    lk.unlock();
    writer_.write(sample_);
    lk.lock();
    if (stop) return;
    cv_.wait_for(lk, period_, [&] { return changed_ || stop_; });
  }
}

}  // namespace uvms::node

#pragma once
// The interface every vendor backend of the dds/ layer implements (private to dds/: only the
// backends and endpoint.cpp include it). Participant, Writer<T> and Reader<T> call through it;
// the vendor is chosen per participant (Participant::Options::vendor).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dds/endpoint.hpp"

namespace uvms::dds::detail {

// Shared wake-up machinery of readers and writers: a generation counter under a mutex that the
// backend's listeners bump and the node's waits sleep on.
class Waitable {
 public:
  explicit Waitable(const std::atomic<bool>& shutdown) : shutdown_(shutdown) {}
  void notify() {
    {
      std::lock_guard lk(m_);
      ++generation_;
    }
    cv_.notify_all();
  }
  std::uint64_t generation() {
    std::lock_guard lk(m_);
    return generation_;
  }
  // Waits until the generation moves past `seen`, shutdown, or the deadline.
  WaitResult wait_past(std::uint64_t seen, std::chrono::steady_clock::time_point deadline) {
    std::unique_lock lk(m_);
    const bool woke =
        cv_.wait_until(lk, deadline, [&] { return generation_ != seen || shutdown_; });
    if (shutdown_) return WaitResult::kShutdown;
    return woke ? WaitResult::kReady : WaitResult::kTimeout;
  }

 private:
  const std::atomic<bool>& shutdown_;
  std::mutex m_;
  std::condition_variable cv_;
  std::uint64_t generation_ = 0;
};

// Waits for pred() with the waitable's notifications as wake-ups.
template <class Pred>
WaitResult wait_for(Waitable& w, const std::atomic<bool>& shutdown,
                    std::chrono::nanoseconds timeout, Pred pred) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (shutdown) return WaitResult::kShutdown;
    const auto seen = w.generation();
    if (pred()) return WaitResult::kReady;
    const auto r = w.wait_past(seen, deadline);
    if (r == WaitResult::kShutdown) return r;
    if (r == WaitResult::kTimeout) return pred() ? WaitResult::kReady : WaitResult::kTimeout;
  }
}

class WriterImpl {
 public:
  virtual ~WriterImpl() = default;
  virtual bool write(const void* sample) = 0;
  virtual std::size_t matched() const = 0;
  virtual WaitResult wait_matched(std::size_t n, std::chrono::nanoseconds timeout) = 0;
  virtual bool wait_acknowledged(std::chrono::nanoseconds timeout) = 0;
  virtual std::uint64_t deadline_missed() const = 0;
};

class ReaderImpl {
 public:
  virtual ~ReaderImpl() = default;
  virtual bool take_next(void* sample) = 0;
  virtual bool take_next(void* sample, SampleMeta& meta) = 0;
  virtual std::uint64_t unread() = 0;
  virtual WaitResult wait_data(std::chrono::nanoseconds timeout) = 0;
  virtual std::size_t matched() const = 0;
  virtual WaitResult wait_matched(std::size_t n, std::chrono::nanoseconds timeout) = 0;
  virtual std::uint64_t lost() const = 0;
  virtual std::uint64_t deadline_missed() const = 0;
};

// Remote participants' USER_DATA by GUID prefix, kept by each backend's discovery.
class PeerUserData {
 public:
  using Prefix = std::array<std::uint8_t, 12>;
  static Prefix prefix_of(const Guid& g) {
    Prefix p{};
    std::copy(g.begin(), g.begin() + 12, p.begin());
    return p;
  }
  void set(const Prefix& p, std::string data) {
    std::lock_guard lk(m_);
    for (auto& [k, v] : peers_) {
      if (k == p) {
        v = std::move(data);
        return;
      }
    }
    peers_.emplace_back(p, std::move(data));
  }
  void erase(const Prefix& p) {
    std::lock_guard lk(m_);
    peers_.erase(std::remove_if(peers_.begin(), peers_.end(),
                                [&](const auto& e) { return e.first == p; }),
                 peers_.end());
  }
  std::optional<std::string> find(const Prefix& p) const {
    std::lock_guard lk(m_);
    for (const auto& [k, v] : peers_) {
      if (k == p) return v;
    }
    return std::nullopt;
  }

 private:
  mutable std::mutex m_;
  std::vector<std::pair<Prefix, std::string>> peers_;
};

class ParticipantImpl {
 public:
  explicit ParticipantImpl(const Participant::Options& o) : options_(o) {}
  virtual ~ParticipantImpl() = default;

  virtual WriterImpl* make_writer(const TopicKey& key, std::string_view profile,
                                  const EndpointOptions& options) = 0;
  virtual ReaderImpl* make_reader(const TopicKey& key, std::string_view profile,
                                  std::function<void(ReaderImpl&)> on_data,
                                  const EndpointOptions& options) = 0;
  virtual std::vector<Participant::DiscoveredTopic> discovered_topics() const = 0;
  virtual std::optional<std::string> peer_user_data(const Guid& endpoint) const = 0;

  void add(Waitable* w) {
    std::lock_guard lk(waitables_m_);
    waitables_.push_back(w);
  }
  void remove(Waitable* w) {
    std::lock_guard lk(waitables_m_);
    waitables_.erase(std::remove(waitables_.begin(), waitables_.end(), w), waitables_.end());
  }
  void shutdown() {
    shutdown_ = true;
    std::lock_guard lk(waitables_m_);
    for (auto* w : waitables_) w->notify();
  }

  const Participant::Options options_;
  std::atomic<bool> shutdown_{false};

 private:
  std::mutex waitables_m_;
  std::vector<Waitable*> waitables_;
};

std::unique_ptr<ParticipantImpl> make_fastdds_participant(const Participant::Options& o);
std::unique_ptr<ParticipantImpl> make_cyclonedds_participant(const Participant::Options& o);

}  // namespace uvms::dds::detail

namespace uvms::dds::detail {

/// An endpoint profile's QoS in vendor-neutral terms. The profiles file's QoS elements are the
/// one table of every profile: Fast DDS loads the file itself, the Cyclone backend reads it
/// through read_endpoint_qos and sets the same policies, so the two vendors cannot drift.
struct EndpointQos {
  bool reliable = true;
  std::chrono::nanoseconds max_blocking{100'000'000};
  bool transient_local = false;
  bool keep_all = false;
  int depth = 1;
  int max_samples = -1;  ///< -1: unlimited
  int max_instances = -1;
  int max_samples_per_instance = -1;
  std::chrono::nanoseconds deadline{0};  ///< 0: infinite
};

/// The QoS of data_writer (writer = true) or data_reader profile `profile` of `file`; throws
/// DdsError when the file or the profile is missing.
EndpointQos read_endpoint_qos(const std::filesystem::path& file, std::string_view profile,
                              bool writer);

}  // namespace uvms::dds::detail

#pragma once
// Every sample a node takes from DDS passes its topic's gate (DESIGN.md section 10.5):
//
// 1. Content (node/sample_checks.hpp): finite, in range, a plausible seq and state_seq.
// 2. Writer binding. Every participant of a run carries its identity in its USER_DATA QoS,
//    "uvms run=RUN role=ROLE" (uvms-compose passes the run id in UVMS_RUN_ID; the role is
//    the node program's: plant, observer, controller, optimizer, recorder, compose, replay).
//    A topic's gate accepts writers of the role that owns the topic, in this run (any run when
//    this node has no run id). A single-writer topic binds to the first such writer and
//    rebinds only once that writer's participant is gone from discovery (left, or its DDS
//    lease expired): a second writer of the role meanwhile, or any writer of another role or
//    run or without an identity, is a foreign writer. Optimiser gains accept every optimiser.
//    Binding is per vehicle (the sample's key): in a fleet, every vehicle's plant writes
//    uvms/state, and a reader of all vehicles (the recorder, the optimiser pool) binds to each.
//
// A refused sample never reaches the node: nothing changes, and it is counted per topic and
// reason (metrics "rejected"; uvms-compose sums them into summary.json). Samples of bound
// writers cost a 16-byte compare and the content checks: no allocation, no lock contention.

#include <array>
#include <atomic>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "dds/endpoint.hpp"
#include "dds/identity.hpp"
#include "node/sample_checks.hpp"

namespace uvms::node {

using dds::Identity;
using dds::parse_user_data;
using dds::to_user_data;

/// Which writers a topic's gate accepts.
struct WriterRule {
  std::vector<std::string> roles;  ///< the roles that write the topic; empty: any role of the run
  bool single = true;              ///< bind to one writer (false: every writer of the role)
};
/// The rule of each topic (uvms/state -> the plant, single; uvms/gains -> optimizers, all; ...).
WriterRule writer_rule(std::string_view topic);

/// A node's gates and their counts.
class Intake {
 public:
  /// `self`: this node's identity (its run decides which runs are foreign).
  Intake(dds::Participant& p, Identity self, SampleLimits limits);

  /// The gate of a reader of `spec` (uvms/...), with the topic's writer rule.
  template <class T>
  dds::Gate<T> gate(const dds::TopicSpec<T>& spec) {
    return gate(spec, writer_rule(spec.name));
  }
  template <class T>
  dds::Gate<T> gate(const dds::TopicSpec<T>& spec, WriterRule rule) {
    TopicGate& g = add(spec.name, std::move(rule));
    return [this, &g](const T& m, const dds::SampleMeta& meta) {
      if (auto r = check(m, limits_)) return g.refuse(*r);
      if (!accept_writer(g, meta.writer, m.vehicle())) return g.refuse(Reject::kForeignWriter);
      return true;
    };
  }

  /// Refused samples, all topics and reasons.
  std::uint64_t rejected() const;
  /// {topic: {reason: n}} for the topics with refusals (metrics "rejected").
  nlohmann::json metrics() const;
  const Identity& self() const { return self_; }
  const SampleLimits& limits() const { return limits_; }

 private:
  struct TopicGate {
    std::string topic;
    WriterRule rule;
    std::array<std::atomic<std::uint64_t>, kRejectReasons> counts{};
    // Binding (under m): the bound writer per vehicle (fixed capacity: a fleet is small).
    std::mutex m;
    std::vector<std::pair<std::uint32_t, dds::Guid>> bound;
    // Writers seen and whether they hold the topic's role in this run (few: fixed capacity).
    std::vector<std::pair<dds::Guid, bool>> seen;
    bool refuse(Reject r) {
      counts[static_cast<std::size_t>(r)].fetch_add(1, std::memory_order_relaxed);
      return false;
    }
  };
  TopicGate& add(std::string_view topic, WriterRule rule);
  bool accept_writer(TopicGate& g, const dds::Guid& writer, std::uint32_t vehicle);
  // Whether `writer`'s participant says it holds g's role in our run (nullopt: not discovered).
  std::optional<bool> entitled(const TopicGate& g, const dds::Guid& writer) const;

  dds::Participant& p_;
  Identity self_;
  SampleLimits limits_;
  std::deque<TopicGate> gates_;  // stable addresses: the gates point into it
};

}  // namespace uvms::node

#pragma once
// Whether the peers a node waits for are alive, from their uvms/health heartbeats (DESIGN.md
// section 10.3: liveness from DDS, never from a data timeout alone). Every node publishes its
// health from its own thread every health_period(dds.liveness_timeout_s), so a node busy in a
// long computation (an optimiser mid-solve, a controller waiting for it) still shows as alive.
// A peer is alive while its heartbeats are less than dds.liveness_timeout_s apart; its pid
// tells a restarted process from the one that was there before.
//
// (Fast DDS 2.9's LIVELINESS QoS was tried first: after a writer's process was killed and
// restarted, the readers never saw the new writer alive, and in the full graph they did not
// see the killed one lose its liveliness either: eProsima/Fast-DDS#4373 and #4610, fixed in
// later releases.)

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "dds/endpoint.hpp"

namespace uvms::node {

/// The health heartbeat period for a liveness timeout: a quarter of it, within [50 ms, 1 s].
std::chrono::milliseconds health_period(double liveness_timeout_s);

/// The names of the scenario's processes that run `command` (e.g. "uvms-optimizer") for this
/// vehicle: in a fleet, not another vehicle's, nor an optimiser instance that does not solve
/// for this one.
std::vector<std::string> nodes_running(const config::Scenario& s, std::string_view command);

class PeerLiveness {
 public:
  using Clock = std::chrono::steady_clock;

  /// Watches the nodes named `nodes` on uvms/health.
  /// gate: the health reader's (node/intake.hpp: nodes of this run only; none: every sample).
  PeerLiveness(dds::Participant& p, const config::Scenario& s, std::vector<std::string> nodes,
               dds::Gate<uvms::Health> gate = {});

  /// Takes the health samples received; a watched node silent for longer than the timeout
  /// is marked gone (and counted in changes()).
  void poll(Clock::time_point now);
  /// Every watched node is alive (false if none is watched).
  bool all_alive() const;
  /// Moves whenever a watched node is lost or comes back as another process (a new pid): a
  /// peer that is alive now with the same changes() as at some earlier moment is the same
  /// process, alive all along.
  std::uint64_t changes() const { return changes_; }
  std::size_t watched() const { return peers_.size(); }

 private:
  struct Peer {
    std::int32_t pid = 0;
    Clock::time_point last{};
    bool alive = false;
  };
  Clock::duration timeout_;
  std::map<std::string, Peer> peers_;
  dds::Reader<uvms::Health> reader_;
  std::uint64_t changes_ = 0;
};

}  // namespace uvms::node

#include "node/peer_liveness.hpp"

#include <algorithm>
#include <filesystem>

#include "dds/convert.hpp"

namespace uvms::node {

std::chrono::milliseconds health_period(double liveness_timeout_s) {
  const auto quarter = std::chrono::milliseconds(static_cast<long>(liveness_timeout_s * 250.0));
  return std::clamp(quarter, std::chrono::milliseconds(50), std::chrono::milliseconds(1000));
}

std::vector<std::string> nodes_running(const config::Scenario& s, std::string_view command) {
  std::vector<std::string> out;
  for (const auto& p : s.processes) {
    if (std::filesystem::path(p.command).filename() != command) continue;
    // A fleet: another vehicle's node, or an optimiser instance that does not solve for ours.
    if (const auto v = config::process_vehicle(p); v && *v != s.vehicle) continue;
    if (const auto j = config::process_instance(p);
        j && command == "uvms-optimizer" && !config::serves(s, *j, s.vehicle)) {
      continue;
    }
    out.push_back(p.name);
  }
  return out;
}

PeerLiveness::PeerLiveness(dds::Participant& p, const config::Scenario& s,
                           std::vector<std::string> nodes, dds::Gate<uvms::Health> gate)
    : timeout_(std::chrono::duration_cast<Clock::duration>(dds::seconds(s.dds.liveness_timeout_s))),
      reader_(p, dds::topics::kHealth, dds::topics::kHealth.reader_profile, {}, std::move(gate)) {
  for (auto& n : nodes) peers_.emplace(std::move(n), Peer{});
}

void PeerLiveness::poll(Clock::time_point now) {
  reader_.take_all([&](const uvms::Health& h) {
    // By name alone: names are unique in the graph, and the optimiser pool serves every
    // vehicle under its own (vehicle 0) key.
    const auto it = peers_.find(h.node().to_string());
    if (it == peers_.end()) return;
    Peer& peer = it->second;
    if (h.node_state() == uvms::NODE_STOPPING) {  // leaving: gone now, not after the timeout
      if (peer.alive) ++changes_;
      peer.alive = false;
      return;
    }
    if (peer.pid != 0 && peer.pid != h.pid()) ++changes_;  // restarted: another process
    peer.pid = h.pid();
    peer.last = now;
    peer.alive = true;
  });
  for (auto& [name, peer] : peers_) {
    if (peer.alive && now - peer.last > timeout_) {
      peer.alive = false;
      ++changes_;
    }
  }
}

bool PeerLiveness::all_alive() const {
  if (peers_.empty()) return false;
  return std::all_of(peers_.begin(), peers_.end(), [](const auto& p) { return p.second.alive; });
}

}  // namespace uvms::node

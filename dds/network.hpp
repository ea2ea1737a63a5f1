#pragma once
// A participant's network (DESIGN.md section 10.6): which interfaces it uses, where it looks
// for peers, and whether it discovers them by unicast peers or through a Fast DDS discovery
// server. The transport and discovery parts of each vendor's configuration are generated from
// this (fastdds_network_xml, cyclone_network_xml); the XML files keep the rest (leases, QoS).

#include <string>
#include <vector>

namespace uvms::dds {

enum class Discovery {
  kPeers,   ///< unicast to every peer address, on the ports of participant indices 0..N-1
  kServer,  ///< Fast DDS only: a client of the discovery server (`fastdds discovery`)
};

struct Network {
  /// IPv4 addresses of the interfaces the participant sends and listens on.
  std::vector<std::string> interfaces{"127.0.0.1"};
  /// IPv4 addresses probed for participants (Discovery::kPeers).
  std::vector<std::string> peers{"127.0.0.1"};
  /// Participant indices probed per peer address: 0..participants-1. Every participant of a
  /// graph must agree on it (the ports are derived from the index).
  int participants = 32;
  Discovery discovery = Discovery::kPeers;
  std::string server_address{};  ///< Discovery::kServer: the server's IPv4 address
  int server_port = 11811;       ///< its UDP port
  int server_id = 0;             ///< its `fastdds discovery -i` id (its GUID prefix)

  bool operator==(const Network&) const = default;
};

/// A Fast DDS XML profiles document with one UDPv4 transport and a participant profile named
/// `profile` holding this network (transport, initial peers or discovery server).
std::string fastdds_network_xml(const Network& n, const std::string& profile);

/// The default participant profile for `fastdds discovery -x FILE`: the server on the same
/// interfaces as its clients. (Without it the server, on every interface, answers a client of
/// its own host on 127.0.0.1, where a client on another interface does not listen.)
std::string fastdds_server_xml(const Network& n);

/// A Cyclone DDS configuration fragment (<CycloneDDS>...) with this network; applied after
/// the configuration file, so every participant's interfaces and peers come from here.
/// Throws DdsError for Discovery::kServer (Cyclone cannot be a client of it).
std::string cyclone_network_xml(const Network& n);

/// The GUID prefix of `fastdds discovery -i id` ("44.53.<id>.5f.45.50.52.4f.53.49.4d.41").
std::string discovery_server_prefix(int id);

}  // namespace uvms::dds

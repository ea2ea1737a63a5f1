#include "dds/network.hpp"

#include <arpa/inet.h>

#include <cstdio>

#include "dds/participant.hpp"

namespace uvms::dds {
namespace {

// The generated XML holds these verbatim: dotted IPv4 only.
void check(const Network& n) {
  const auto ipv4 = [](const std::string& a) {
    in_addr out{};
    return inet_pton(AF_INET, a.c_str(), &out) == 1;
  };
  const auto list = [&](const std::vector<std::string>& v, const char* what) {
    if (v.empty()) throw DdsError(std::string("DDS network: no ") + what);
    for (const auto& a : v) {
      if (!ipv4(a)) {
        throw DdsError(std::string("DDS network: '") + a + "' in the " + what +
                       " is not an IPv4 address");
      }
    }
  };
  list(n.interfaces, "interfaces");
  if (n.discovery == Discovery::kPeers) list(n.peers, "peers");
  if (n.discovery == Discovery::kServer) list({n.server_address}, "discovery server address");
  if (n.participants < 1 || n.participants > 120) {
    throw DdsError("DDS network: " + std::to_string(n.participants) +
                   " participants per host is outside 1..120");
  }
  if (n.server_port < 1 || n.server_port > 65535 || n.server_id < 0 || n.server_id > 255) {
    throw DdsError("DDS network: discovery server port or id out of range");
  }
}

}  // namespace

std::string discovery_server_prefix(int id) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "44.53.%02x.5f.45.50.52.4f.53.49.4d.41", id & 0xff);
  return buf;
}

std::string fastdds_network_xml(const Network& n, const std::string& profile) {
  check(n);
  const std::string transport = profile + "_udp";
  std::string x =
      "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
      "<profiles xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n"
      "  <transport_descriptors>\n    <transport_descriptor>\n"
      "      <transport_id>" + transport + "</transport_id>\n      <type>UDPv4</type>\n"
      "      <interfaceWhiteList>\n";
  for (const auto& a : n.interfaces) x += "        <address>" + a + "</address>\n";
  x += "      </interfaceWhiteList>\n"
       "      <maxInitialPeersRange>" + std::to_string(n.participants) +
       "</maxInitialPeersRange>\n"
       // 4 MB receive buffers: a 1 kHz graph's bursts (the recorder's history) overflowed the
       // default 208 KB and cost retransmissions.
       "      <sendBufferSize>1048576</sendBufferSize>\n"
       "      <receiveBufferSize>4194304</receiveBufferSize>\n"
       "    </transport_descriptor>\n  </transport_descriptors>\n"
       "  <participant profile_name=\"" + profile + "\">\n    <rtps>\n"
       "      <useBuiltinTransports>false</useBuiltinTransports>\n"
       "      <userTransports><transport_id>" + transport + "</transport_id></userTransports>\n"
       "      <builtin>\n";
  if (n.discovery == Discovery::kServer) {
    x += "        <discovery_config>\n          <discoveryProtocol>CLIENT</discoveryProtocol>\n"
         "          <discoveryServersList>\n"
         "            <RemoteServer prefix=\"" + discovery_server_prefix(n.server_id) + "\">\n"
         "              <metatrafficUnicastLocatorList><locator><udpv4><address>" +
         n.server_address + "</address><port>" + std::to_string(n.server_port) +
         "</port></udpv4></locator></metatrafficUnicastLocatorList>\n"
         "            </RemoteServer>\n          </discoveryServersList>\n"
         "        </discovery_config>\n";
  } else {
    x += "        <initialPeersList>\n";
    for (const auto& a : n.peers) {
      x += "          <locator><udpv4><address>" + a + "</address></udpv4></locator>\n";
    }
    x += "        </initialPeersList>\n";
  }
  x += "      </builtin>\n    </rtps>\n  </participant>\n</profiles>\n";
  return x;
}

std::string fastdds_server_xml(const Network& n) {
  check(n);
  std::string x =
      "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
      "<profiles xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n"
      "  <transport_descriptors>\n    <transport_descriptor>\n"
      "      <transport_id>uvms_server_udp</transport_id>\n      <type>UDPv4</type>\n"
      "      <interfaceWhiteList>\n";
  for (const auto& a : n.interfaces) x += "        <address>" + a + "</address>\n";
  x += "      </interfaceWhiteList>\n"
       "    </transport_descriptor>\n  </transport_descriptors>\n"
       "  <participant profile_name=\"uvms_discovery_server\" is_default_profile=\"true\">\n"
       "    <rtps>\n"
       "      <prefix>" + discovery_server_prefix(n.server_id) + "</prefix>\n"
       "      <useBuiltinTransports>false</useBuiltinTransports>\n"
       "      <userTransports><transport_id>uvms_server_udp</transport_id></userTransports>\n"
       "      <builtin>\n"
       "        <discovery_config><discoveryProtocol>SERVER</discoveryProtocol></discovery_config>\n"
       "        <metatrafficUnicastLocatorList><locator><udpv4><address>" + n.server_address +
       "</address><port>" + std::to_string(n.server_port) +
       "</port></udpv4></locator></metatrafficUnicastLocatorList>\n"
       "      </builtin>\n"
       "    </rtps>\n  </participant>\n</profiles>\n";
  return x;
}

std::string cyclone_network_xml(const Network& n) {
  if (n.discovery == Discovery::kServer) {
    throw DdsError("Cyclone DDS cannot be a client of the Fast DDS discovery server "
                   "(dds.discovery: server needs dds.vendor fastdds for every process)");
  }
  check(n);
  std::string x = "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain id=\"any\"><General>"
                  "<Interfaces>";
  for (const auto& a : n.interfaces) x += "<NetworkInterface address=\"" + a + "\"/>";
  x += "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
       "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>" +
       std::to_string(n.participants - 1) + "</MaxAutoParticipantIndex><Peers>";
  for (const auto& a : n.peers) x += "<Peer address=\"" + a + "\"/>";
  x += "</Peers></Discovery></Domain></CycloneDDS>";
  return x;
}

}  // namespace uvms::dds

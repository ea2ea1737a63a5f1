#pragma once
// Defaults of the tools run without a scenario (uvms-topic, uvms-bag play, tests).

#include <filesystem>
#include <optional>
#include <string_view>

#include "dds/participant.hpp"

namespace uvms::dds {

/// The QoS profile file for tools run without a scenario: $UVMS_PROFILES_FILE, else the
/// installed copy beside the executable (bin/../share/uvms/qos/), else the source tree's.
std::filesystem::path default_profiles_file();

/// The Cyclone DDS configuration of tools run without a scenario: $UVMS_CYCLONE_CONFIG_FILE,
/// else cyclonedds.xml beside the default profiles file.
std::filesystem::path default_cyclone_config_file();

/// The network of tools run without a scenario: loopback, or $UVMS_DDS_INTERFACES and
/// $UVMS_DDS_PEERS (comma-separated IPv4 addresses; the peers default to the interfaces),
/// $UVMS_DDS_DISCOVERY_SERVER (ADDRESS[:PORT]: a client of that Fast DDS discovery server)
/// and $UVMS_DDS_PARTICIPANTS (participant indices probed, 32). Bad values throw DdsError.
Network default_network();

/// "fastdds" or "cyclonedds"; nullopt for anything else.
std::optional<Vendor> parse_vendor(std::string_view name);
std::string_view vendor_name(Vendor v);

/// The vendor of tools run without a scenario: $UVMS_DDS_VENDOR when set (a bad value throws
/// DdsError), else Cyclone DDS (the default of the scenarios too).
Vendor default_vendor();

}  // namespace uvms::dds

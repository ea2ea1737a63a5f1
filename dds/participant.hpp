#pragma once
// Vendor-neutral typed DDS layer (DESIGN.md sections 2 and 10.4). Nodes talk to topics through
// Participant, Writer<T> and Reader<T>; no DDS vendor header appears here. Each participant
// runs on Fast DDS or Cyclone DDS (Options::vendor); the two interoperate on one domain. QoS
// comes from the profiles named by each topic (deploy/qos/fastdds_profiles.xml, read by both
// backends), never from code; transport and discovery from each vendor's own file.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dds/network.hpp"

namespace uvms::dds {

namespace detail {
class ParticipantImpl;
}

/// A DDS GUID: 12-byte participant prefix + 4-byte entity id.
using Guid = std::array<std::uint8_t, 16>;

/// The DDS implementation a participant runs on.
enum class Vendor { kFastdds, kCyclonedds };

/// Raised when an entity cannot be created (bad profile file, unknown profile, no backend).
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One DDS domain participant of a node, created from a named participant profile.
/// Thread-safe; readers and writers must not outlive it.
class Participant {
 public:
  struct Options {
    int domain = 0;                        ///< DDS domain id, [0, 232]
    Vendor vendor = Vendor::kFastdds;
    std::filesystem::path profiles_file{};  ///< QoS profiles (+ Fast DDS transport) XML, required
    /// Cyclone DDS only: its transport and discovery XML (deploy/qos/cyclonedds.xml), passed
    /// to dds_create_domain, followed by $CYCLONEDDS_URI when that is set (later wins).
    std::filesystem::path cyclone_config_file{};
    std::string profile = "uvms_participant";  ///< Fast DDS participant profile
    std::string name = "uvms";             ///< participant name, shown in discovery
    bool track_discovery = false;          ///< remember remote endpoints (tools)
    /// Participant USER_DATA QoS, seen by every peer in discovery: the node's identity
    /// ("uvms run=ID role=ROLE", node/identity.hpp). Empty: none.
    std::string user_data{};
    /// DDS Security (DESIGN.md section 10.5): a folder made by `uvms-compose security init`
    /// (ca.pem, governance.p7s, NAME.pem, NAME.key, NAME.permissions.p7s). Empty: no security.
    std::filesystem::path security_dir{};
    std::string security_identity{};  ///< NAME: this participant's certificate in security_dir
    /// Interfaces, peers and discovery (dds/network.hpp); the default is loopback.
    Network network{};
  };

  /// Throws DdsError with a one-line reason on failure.
  explicit Participant(const Options& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// Wakes every waiter of this participant's readers and writers; later waits return
  /// immediately with kShutdown. Safe to call from any thread, more than once.
  void shutdown();
  bool is_shutdown() const;

  int domain() const;

  /// A topic seen in discovery (requires Options::track_discovery), with live endpoints.
  struct DiscoveredTopic {
    std::string name;
    std::string type_name;
    int writers = 0;
    int readers = 0;
  };
  /// Remote topics by name; the local participant's own endpoints are excluded.
  std::vector<DiscoveredTopic> discovered_topics() const;
  const Options& options() const;

  /// The USER_DATA of the remote participant that owns `endpoint` (a writer's or reader's
  /// GUID: its 12-byte prefix is the participant's); nullopt while that participant is not
  /// (or no longer) discovered. Not for a 1 kHz path: takes a lock, may allocate.
  std::optional<std::string> peer_user_data(const Guid& endpoint) const;

  detail::ParticipantImpl& impl() { return *impl_; }

 private:
  std::unique_ptr<detail::ParticipantImpl> impl_;
};

/// Outcome of a wait.
enum class WaitResult { kReady, kTimeout, kShutdown };

}  // namespace uvms::dds

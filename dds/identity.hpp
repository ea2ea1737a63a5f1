#pragma once
// A participant's identity in its USER_DATA QoS (DESIGN.md section 10.5): "uvms run=RUN
// role=ROLE". uvms-compose passes the run id to its children (UVMS_RUN_ID); the role is the
// program's: plant, observer, controller, optimizer, recorder, compose, replay, topic.
// node/intake.hpp accepts a topic's samples only from writers of its role in the run.

#include <optional>
#include <string>
#include <string_view>

namespace uvms::dds {

struct Identity {
  std::string run;   ///< the run id (empty: not started by uvms-compose)
  std::string role;  ///< the program's role
};

inline std::string to_user_data(const Identity& id) {
  return "uvms run=" + id.run + " role=" + id.role;
}

/// nullopt unless `data` is "uvms run=RUN role=ROLE" with a role.
inline std::optional<Identity> parse_user_data(std::string_view data) {
  constexpr std::string_view kRun = "uvms run=", kRole = " role=";
  if (data.substr(0, kRun.size()) != kRun) return std::nullopt;
  const auto role_at = data.rfind(kRole);
  if (role_at == std::string_view::npos || role_at < kRun.size()) return std::nullopt;
  Identity id;
  id.run = std::string(data.substr(kRun.size(), role_at - kRun.size()));
  id.role = std::string(data.substr(role_at + kRole.size()));
  if (id.role.empty()) return std::nullopt;
  return id;
}

}  // namespace uvms::dds

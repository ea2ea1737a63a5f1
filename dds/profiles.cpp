#include "dds/profiles.hpp"

#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

namespace uvms::dds {

std::filesystem::path default_profiles_file() {
  if (const char* env = std::getenv("UVMS_PROFILES_FILE"); env != nullptr && *env != '\0') {
    return env;
  }
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share/uvms/qos/fastdds_profiles.xml";
    if (std::filesystem::exists(installed)) return installed;
  }
  return std::filesystem::path(UVMS_SOURCE_DIR) / "deploy/qos/fastdds_profiles.xml";
}

std::filesystem::path default_cyclone_config_file() {
  if (const char* env = std::getenv("UVMS_CYCLONE_CONFIG_FILE"); env != nullptr && *env != '\0') {
    return env;
  }
  return default_profiles_file().parent_path() / "cyclonedds.xml";
}

namespace {
std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const auto comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? comma : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}
std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::string(v) : fallback;
}
}  // namespace

Network default_network() {
  Network n;
  n.interfaces = split_list(env_or("UVMS_DDS_INTERFACES", "127.0.0.1"));
  n.peers = split_list(env_or("UVMS_DDS_PEERS", env_or("UVMS_DDS_INTERFACES", "127.0.0.1")));
  const std::string server = env_or("UVMS_DDS_DISCOVERY_SERVER", "");
  if (!server.empty()) {
    n.discovery = Discovery::kServer;
    const auto colon = server.rfind(':');
    n.server_address = server.substr(0, colon);
    if (colon != std::string::npos) {
      try {
        n.server_port = std::stoi(server.substr(colon + 1));
      } catch (const std::exception&) {
        throw DdsError("UVMS_DDS_DISCOVERY_SERVER: expected ADDRESS[:PORT], got '" + server + "'");
      }
    }
  }
  const std::string count = env_or("UVMS_DDS_PARTICIPANTS", "32");
  try {
    n.participants = std::stoi(count);
  } catch (const std::exception&) {
    throw DdsError("UVMS_DDS_PARTICIPANTS: expected a number, got '" + count + "'");
  }
  // Checked as the vendors' configuration is generated (dds/network.cpp): one line each.
  return n;
}

std::optional<Vendor> parse_vendor(std::string_view name) {
  if (name == "fastdds") return Vendor::kFastdds;
  if (name == "cyclonedds") return Vendor::kCyclonedds;
  return std::nullopt;
}

std::string_view vendor_name(Vendor v) {
  return v == Vendor::kCyclonedds ? "cyclonedds" : "fastdds";
}

Vendor default_vendor() {
  const char* env = std::getenv("UVMS_DDS_VENDOR");
  if (env == nullptr || *env == '\0') return Vendor::kCyclonedds;
  if (auto v = parse_vendor(env)) return *v;
  throw DdsError(std::string("UVMS_DDS_VENDOR: expected fastdds or cyclonedds, got '") + env + "'");
}

}  // namespace uvms::dds

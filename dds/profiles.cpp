#include "dds/profiles.hpp"

#include <unistd.h>

#include <cstdlib>
#include <string>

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

#include "dds/security.hpp"

#include <system_error>

#include "dds/participant.hpp"

namespace uvms::dds {

SecurityFiles security_files(const std::filesystem::path& dir, const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path d = fs::absolute(dir);
  if (!fs::is_directory(d)) {
    throw DdsError("DDS Security: " + d.string() +
                   " is not a directory; make it with uvms-compose security init " + d.string());
  }
  if (name.empty()) throw DdsError("DDS Security: no identity name for this participant");
  SecurityFiles f{d / "ca.pem", d / "governance.p7s", d / (name + ".pem"), d / (name + ".key"),
                  d / (name + ".permissions.p7s")};
  for (const auto* p : {&f.ca, &f.governance, &f.certificate, &f.key, &f.permissions}) {
    std::error_code ec;
    const auto size = fs::file_size(*p, ec);
    if (ec || size == 0) {
      throw DdsError("DDS Security: " + p->string() + (ec ? " is missing" : " is empty") +
                     "; make it with uvms-compose security init " + d.string() +
                     " --scenario FILE (identity '" + name + "')");
    }
  }
  return f;
}

std::string file_uri(const std::filesystem::path& p) {
  return "file://" + std::filesystem::absolute(p).string();
}

}  // namespace uvms::dds

#pragma once
// DDS Security files of one participant (DESIGN.md section 10.5), as `uvms-compose security
// init DIR` makes them: the builtin plugins PKI-DH (authentication), Access-Permissions and
// AES-GCM-GMAC (encryption), which both vendors' Debian builds ship.
//
//   DIR/ca.pem                  identity CA and permissions CA (one CA)
//   DIR/governance.p7s          the domain's rules, signed by the CA
//   DIR/NAME.pem, DIR/NAME.key  NAME's identity certificate and private key
//   DIR/NAME.permissions.p7s    what NAME may publish and subscribe, signed by the CA

#include <filesystem>
#include <string>

namespace uvms::dds {

struct SecurityFiles {
  std::filesystem::path ca, governance, certificate, key, permissions;  ///< absolute
};

/// The files of identity `name` in `dir`. Throws DdsError naming the first one that is missing
/// or empty ("DDS Security: DIR/plant.pem is missing; make it with uvms-compose security init").
SecurityFiles security_files(const std::filesystem::path& dir, const std::string& name);

/// "file://" + absolute path: the only URI form both vendors accept (Fast DDS 2.9 refuses
/// file:/path).
std::string file_uri(const std::filesystem::path& p);

}  // namespace uvms::dds

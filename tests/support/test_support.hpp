#pragma once
// Helpers for integration tests: private DDS domains and child processes.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "dds/participant.hpp"

namespace uvms::testing {

/// Directory of the built executables and the project's source tree (compile definitions).
std::filesystem::path bin_dir();
std::filesystem::path source_dir();
/// The project's QoS profile file.
std::filesystem::path profiles_file();
/// The source tree's Cyclone DDS configuration (deploy/qos/cyclonedds.xml).
std::filesystem::path cyclone_config_file();

/// The vendor the graph tests run on: $UVMS_DDS_VENDOR (tests/deploy/CMakeLists.txt registers
/// the fault and recording tests once per vendor), else Cyclone DDS, the default vendor.
std::string test_vendor_name();
/// The same as the dds/ enum, for the test's own participant.
inline uvms::dds::Vendor test_vendor() {
  return test_vendor_name() == "cyclonedds" ? uvms::dds::Vendor::kCyclonedds
                                            : uvms::dds::Vendor::kFastdds;
}
/// Participant options of a test's own participant on test_vendor().
inline uvms::dds::Participant::Options participant_options(int domain, const std::string& name) {
  return {.domain = domain,
          .vendor = test_vendor(),
          .profiles_file = profiles_file(),
          .cyclone_config_file = cyclone_config_file(),
          .name = name};
}
/// A fresh empty directory under the system temp dir, unique per call.
std::filesystem::path fresh_dir(const std::string& tag);

/// Exclusive use of one DDS domain in [100, 199] for the lifetime of this object, held by a
/// lock file, so parallel tests (and a second test run) never share a domain. The demo uses
/// domain 0 and the benchmarks 200..230.
class DomainLease {
 public:
  DomainLease();
  ~DomainLease();
  DomainLease(const DomainLease&) = delete;
  DomainLease& operator=(const DomainLease&) = delete;
  int domain() const { return domain_; }

 private:
  int domain_ = -1;
  int fd_ = -1;
};

/// A child process in its own process group; killed (whole group) on destruction if alive.
class ChildProcess {
 public:
  /// argv[0] is the executable path. stdout and stderr go to log (or are inherited if empty).
  explicit ChildProcess(const std::vector<std::string>& argv,
                        const std::filesystem::path& log = {},
                        const std::vector<std::string>& extra_env = {});
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  /// Sends sig to the child (not its group).
  void signal(int sig) const;
  /// Waits for exit up to timeout; returns the wait status, or nullopt on timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  bool running();

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
};

/// True if a process with this pid exists (and is not a zombie).
bool process_alive(pid_t pid);
/// Every live process whose command line contains `needle`.
std::vector<pid_t> processes_matching(const std::string& needle);
/// The whole content of a text file ("" if missing).
std::string read_file(const std::filesystem::path& file);

}  // namespace uvms::testing

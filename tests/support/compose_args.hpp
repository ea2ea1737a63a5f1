#pragma once
// The command line of `uvms-compose up deploy/scenarios/grasp.yaml` for an integration test:
// its run folder, private domain, --quiet, a wall-clock timeout and each `--set`.
#include <filesystem>
#include <string>
#include <vector>

#include "tests/support/test_support.hpp"

namespace uvms::testing {

inline std::vector<std::string> grasp_up_args(const std::filesystem::path& out, int domain,
                                              int timeout_s,
                                              const std::vector<std::string>& sets) {
  std::vector<std::string> argv{(bin_dir() / "uvms-compose").string(),
                                "up",
                                (source_dir() / "deploy/scenarios/grasp.yaml").string(),
                                "--out",
                                out.string(),
                                "--domain",
                                std::to_string(domain),
                                "--quiet",
                                "--timeout",
                                std::to_string(timeout_s)};
  for (const auto& s : sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  return argv;
}

}  // namespace uvms::testing

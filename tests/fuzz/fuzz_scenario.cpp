// libFuzzer target: the scenario loader on arbitrary YAML text. Every input must load or be
// refused with config::ConfigError (one line, file:line); anything else escaping is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "config/loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)uvms::config::parse_scenario(text, "fuzz.yaml", {});
  } catch (const uvms::config::ConfigError&) {
  }
  return 0;
}

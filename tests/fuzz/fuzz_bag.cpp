// libFuzzer target: the recording reader (recorder/bag.hpp) on an arbitrary file. It must open
// and read every row, or refuse with BagError ("not a uvms recording", "truncated or damaged").
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "recorder/bag.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                            ("uvms-fuzz-bag-" + std::to_string(::getpid()) + ".db");
  if (std::FILE* f = std::fopen(file.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    uvms::bag::BagReader r(file);
    std::uint64_t rows = 0;
    for (const auto& t : r.topics()) rows += r.count(t.id);
    r.for_each(std::nullopt, [&](const uvms::bag::Row&) { return ++rows < 100000; });
    (void)r.all_meta();
    (void)r.types();
  } catch (const uvms::bag::BagError&) {
  }
  return 0;
}

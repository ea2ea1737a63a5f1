// Writes the seed corpus of the fuzz targets that need binary seeds (run once; the output is
// committed in tests/fuzz/corpus): samples/ one serialized sample of every topic type (first
// byte: the type, as fuzz_samples.cpp reads it), bag/ a small valid recording.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/fields.hpp"
#include "recorder/bag.hpp"

namespace fs = std::filesystem;

namespace {
template <class T>
void sample(const fs::path& dir, int tag, const std::string& name) {
  T m{};
  // Distinct plausible numbers in every numeric member (strings and enums left as default).
  double x = 0.25 * (tag + 1);
  uvms::msg::visit_fields(m, [&](std::string_view, auto& value) {
    using V = std::remove_cvref_t<decltype(value)>;
    if constexpr (uvms::dds::detail::IsStdArray<V>::value) {
      if constexpr (std::is_arithmetic_v<typename V::value_type>) {
        for (auto& e : value) e = static_cast<typename V::value_type>(x += 1.0);
      }
    } else if constexpr (std::is_arithmetic_v<V> && !std::is_same_v<V, bool>) {
      value = static_cast<V>(x += 1.0);
    }
  });
  std::vector<std::uint8_t> bytes;
  if (!uvms::dds::serialize(m, bytes)) return;
  std::ofstream out(dir / name, std::ios::binary);
  const char t = static_cast<char>(tag);
  out.write(&t, 1);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path root(argv[1]);
  fs::create_directories(root / "samples");
  fs::create_directories(root / "bag");
  sample<uvms::State>(root / "samples", 0, "state");
  sample<uvms::Command>(root / "samples", 1, "command");
  sample<uvms::Estimate>(root / "samples", 2, "estimate");
  sample<uvms::Reference>(root / "samples", 3, "reference");
  sample<uvms::Gains>(root / "samples", 4, "gains");
  sample<uvms::Truth>(root / "samples", 5, "truth");
  sample<uvms::Health>(root / "samples", 6, "health");
  const fs::path bag = root / "bag" / "small.db";
  fs::remove(bag);
  {
    uvms::bag::BagWriter w(bag);
    w.set_meta("scenario", "name: seed\n");
    w.add_type("uvms::Command", "struct Command {};");
    const auto id = w.add_topic("uvms/command", "uvms::Command", "stream_reader_history");
    uvms::Command c{};
    std::vector<std::uint8_t> bytes;
    for (int k = 0; k < 3; ++k) {
      c.seq(static_cast<std::uint64_t>(k));
      uvms::dds::serialize(c, bytes);
      w.append(id, {}, static_cast<std::uint64_t>(k + 1), k, k, bytes.data(), bytes.size());
    }
    w.flush();
  }
  std::printf("seeds in %s\n", root.c_str());
  return 0;
}

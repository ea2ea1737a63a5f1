// Runs a libFuzzer target over its corpus without libFuzzer (the regression test of CI): every
// file under each argument (a file or a folder) is one input. Exits non-zero only through the
// target (an abort, a sanitizer, an escaping exception).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::size_t inputs = 0;
  auto run = [&](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    ++inputs;
  };
  for (int i = 1; i < argc; ++i) {
    const fs::path p(argv[i]);
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p)) {
        if (e.is_regular_file()) run(e.path());
      }
    } else if (fs::exists(p)) {
      run(p);
    } else {
      std::fprintf(stderr, "corpus: %s does not exist\n", argv[i]);
      return 2;
    }
  }
  std::printf("corpus: %zu inputs, no crash\n", inputs);
  return inputs > 0 ? 0 : 2;
}

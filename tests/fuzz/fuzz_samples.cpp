// libFuzzer target: bytes -> CDR -> the node edge's checks (node/sample_checks.hpp), as a
// sample from the wire reaches a gate. The first byte picks the topic type; the rest is its
// CDR (encapsulation header included). Deserialisation may refuse; a sample it accepts must
// get a verdict, and an accepted sample must be finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "config/scenario.hpp"
#include "dds/endpoint.hpp"
#include "node/sample_checks.hpp"

namespace {
template <class T>
void one(const std::uint8_t* data, std::size_t size) {
  static const uvms::node::SampleLimits limits = [] {
    uvms::node::SampleLimits l;
    l.last_seq = 20000;
    l.tau_max = uvms::config::PlantSection{}.tau_max;
    return l;
  }();
  T m{};
  if (!uvms::dds::deserialize(data, size, m)) return;
  const auto verdict = uvms::node::check(m, limits);
  if (!verdict && !uvms::node::detail::all_finite(m)) std::abort();  // accepted a NaN
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  switch (data[0] % 7) {
    case 0:
      one<uvms::State>(data + 1, size - 1);
      break;
    case 1:
      one<uvms::Command>(data + 1, size - 1);
      break;
    case 2:
      one<uvms::Estimate>(data + 1, size - 1);
      break;
    case 3:
      one<uvms::Reference>(data + 1, size - 1);
      break;
    case 4:
      one<uvms::Gains>(data + 1, size - 1);
      break;
    case 5:
      one<uvms::Truth>(data + 1, size - 1);
      break;
    default:
      one<uvms::Health>(data + 1, size - 1);
      break;
  }
  return 0;
}

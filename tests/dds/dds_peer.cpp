// Test peer for the dds/ integration tests, run as a separate process, on the vendor
// $UVMS_DDS_VENDOR (default fastdds) with the profiles and Cyclone config beside PROFILES.
//   dds_peer echo   DOMAIN PROFILES IDLE_S   : republishes every catalogue topic X on echo/X
//                                              until nothing arrived for IDLE_S seconds
//   dds_peer stream DOMAIN PROFILES N RATE_HZ: publishes uvms/state seq 1..N at RATE_HZ
//   dds_peer read   DOMAIN PROFILES IDLE_S   : takes uvms/state (reliable, every sample) until
//                                              nothing arrived for IDLE_S seconds after the
//                                              first; prints "dds_peer: read N"
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/profiles.hpp"

using namespace std::chrono_literals;
namespace ud = uvms::dds;

namespace {

struct EchoChannel {
  std::function<bool()> pump;  // moves available samples across; true if any moved
};

template <class T>
EchoChannel make_echo(ud::Participant& p, const ud::TopicSpec<T>& spec,
                      std::vector<std::string>& names) {
  names.push_back("echo/" + std::string(spec.name));
  const ud::TopicSpec<T> out{names.back(), spec.writer_profile, spec.reader_profile,
                             spec.reader_all_profile};
  auto reader = std::make_shared<ud::Reader<T>>(p, spec, spec.reader_all_profile);
  auto writer = std::make_shared<ud::Writer<T>>(p, out);
  return {[reader, writer] {
    return reader->take_all([&](const T& s) { writer->write(s); }) > 0;
  }};
}

int run_echo(ud::Participant& p, double idle_s) {
  std::vector<std::string> names;
  names.reserve(16);  // TopicSpec keeps string_views into names
  std::vector<EchoChannel> channels;
  ud::for_each_topic([&](const auto& spec) { channels.push_back(make_echo(p, spec, names)); });
  channels.push_back(make_echo(p, ud::topics::kReport, names));  // host to host, not recorded
  auto last = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - last < std::chrono::duration<double>(idle_s)) {
    bool any = false;
    for (auto& c : channels) any = c.pump() || any;
    if (any) {
      last = std::chrono::steady_clock::now();
    } else {
      std::this_thread::sleep_for(1ms);
    }
  }
  return 0;
}

int run_stream(ud::Participant& p, long n, double rate_hz) {
  ud::Writer<uvms::State> w(p, ud::topics::kState);
  if (w.wait_for_readers(1, 20s) != ud::WaitResult::kReady) {
    std::fprintf(stderr, "dds_peer: no reader matched within 20 s\n");
    return 2;
  }
  uvms::State s;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / rate_hz));
  auto next = std::chrono::steady_clock::now();
  for (long i = 1; i <= n; ++i) {
    s.seq(static_cast<std::uint64_t>(i));
    s.t_ns(i * 1000000);
    s.q()[0] = static_cast<double>(i);
    if (!w.write(s)) std::fprintf(stderr, "dds_peer: write %ld failed\n", i);
    next += period;
    std::this_thread::sleep_until(next);
  }
  if (!w.wait_for_acknowledgments(20s)) {
    std::fprintf(stderr, "dds_peer: samples not acknowledged within 20 s\n");
    return 3;
  }
  std::printf("dds_peer: wrote %llu, failed %llu\n", static_cast<unsigned long long>(w.written()),
              static_cast<unsigned long long>(w.failed()));
  return w.failed() == 0 ? 0 : 4;
}

int run_read(ud::Participant& p, double idle_s) {
  ud::Reader<uvms::State> r(p, ud::topics::kState, ud::topics::kState.reader_all_profile);
  std::uint64_t n = 0;
  const auto idle = std::chrono::duration<double>(idle_s);
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  for (;;) {
    const auto now = std::chrono::steady_clock::now();
    if (n > 0 ? now - last >= idle : now - start >= 30s) break;
    if (r.wait(100ms) != ud::WaitResult::kReady) continue;
    if (r.take_all([&](const uvms::State&) { ++n; }) > 0) last = std::chrono::steady_clock::now();
  }
  std::printf("dds_peer: read %llu\n", static_cast<unsigned long long>(n));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: dds_peer echo|stream|read DOMAIN PROFILES ...\n");
    return 64;
  }
  try {
    const std::string mode = argv[1];
    const std::filesystem::path profiles = argv[3];
    ud::Participant p({.domain = std::stoi(argv[2]),
                       .vendor = ud::default_vendor(),
                       .profiles_file = profiles,
                       .cyclone_config_file = profiles.parent_path() / "cyclonedds.xml",
                       .name = "dds_peer"});
    if (mode == "echo") return run_echo(p, std::stod(argv[4]));
    if (mode == "read") return run_read(p, std::stod(argv[4]));
    if (mode == "stream" && argc >= 6) return run_stream(p, std::stol(argv[4]), std::stod(argv[5]));
    std::fprintf(stderr, "dds_peer: bad arguments\n");
    return 64;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_peer: %s\n", e.what());
    return 1;
  }
}

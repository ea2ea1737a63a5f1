#pragma once
// Shared parts of the round-trip benchmarks (uvms-bench-roundtrip through the dds/ layer on
// either vendor, uvms-bench-roundtrip-raw straight on Fast DDS, uvms-bench-roundtrip-raw-cyclone
// straight on the Cyclone C API): command line, the sample, the ping pacing, the statistics
// and the JSON report. Only the DDS calls differ between the binaries, so the protocol and the
// arithmetic are identical by construction.
//
// Protocol: ping writes uvms::State samples with seq = 0, 1, 2, ... on "bench/ping" at a fixed
// rate (absolute deadlines: next += period; sleep_until(next)), one outstanding at a time; pong
// writes every sample it receives back unchanged on "bench/pong"; ping takes replies until the
// one with its seq arrives and records steady_clock(now) - t_write. The first `warmup` round
// trips are not recorded. seq = kStopSeq tells pong to exit.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "uvms.h"

namespace uvms::bench {

using Clock = std::chrono::steady_clock;
inline constexpr std::uint64_t kStopSeq = std::numeric_limits<std::uint64_t>::max();

struct Options {
  std::string role;
  int domain = 200;
  std::uint64_t count = 10000;
  double rate_hz = 1000.0;
  std::string profiles = "deploy/qos/fastdds_profiles.xml";
  std::string vendor = "fastdds";  // the layer binary: fastdds or cyclonedds
  std::string cyclone_config = "deploy/qos/cyclonedds.xml";
  std::uint64_t warmup = 200;
  std::string json;
  double reply_timeout_s = 1.0;   // ping: a reply not back within this is counted lost
  double match_timeout_s = 30.0;  // both: discovery of the peer
  double idle_timeout_s = 10.0;   // pong: exit after this long without a ping (once started)
  std::string reply_in = "listener";  // raw only: pong replies in the listener or a thread
  bool print_size = false;
  std::string security_dir;  // layer only: DDS Security with identity bench-ROLE from this folder
};

/// Parses the command line; returns false (after printing) when the program should exit with
/// `code`.
inline bool parse(int argc, char** argv, const char* what, bool raw, Options& o, int& code) {
  CLI::App app{what};
  app.add_option("--role", o.role, "ping or pong")->check(CLI::IsMember({"ping", "pong"}));
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--count", o.count, "measured round trips (after warm-up)");
  app.add_option("--rate-hz", o.rate_hz, "ping rate (Hz)")->check(CLI::PositiveNumber);
  app.add_option("--profiles", o.profiles, "XML profiles file (QoS of both vendors)");
  app.add_option("--cyclone-config", o.cyclone_config, "Cyclone DDS configuration XML");
  if (!raw) {
    app.add_option("--security-dir", o.security_dir,
                   "DDS Security: identity bench-ROLE in this folder (bench/security.sh)");
  }
  if (!raw) {
    app.add_option("--vendor", o.vendor, "DDS vendor of the layer")
        ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  }
  app.add_option("--warmup", o.warmup, "round trips not recorded");
  app.add_option("--json", o.json, "write the result of ping as JSON to this file");
  app.add_option("--reply-timeout", o.reply_timeout_s, "ping: seconds before a reply is lost");
  app.add_option("--match-timeout", o.match_timeout_s, "seconds to wait for the peer");
  app.add_option("--idle-timeout", o.idle_timeout_s, "pong: exit after this long idle (s)");
  if (raw) {
    app.add_option("--reply-in", o.reply_in,
                   "pong: reply from inside on_data_available (listener, the natural fastest) "
                   "or from the main thread woken by a condition variable (thread, the dds/ "
                   "layer's reception path)")
        ->check(CLI::IsMember({"listener", "thread"}));
  }
  app.add_flag("--print-size", o.print_size, "print the serialized sample size and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    code = app.exit(e);
    return false;
  }
  if (!o.print_size && o.role.empty()) {
    std::fprintf(stderr, "--role ping|pong is required\n");
    code = 3;
    return false;
  }
  return true;
}

/// A uvms/state sample with every member set (the payload size is fixed anyway).
inline uvms::State make_sample() {
  uvms::State s;
  s.vehicle(0);
  s.t_ns(1);
  for (std::size_t i = 0; i < 12; ++i) {
    s.q()[i] = 0.1 * static_cast<double>(i);
    s.dq()[i] = 0.2 * static_cast<double>(i);
    s.ddq()[i] = 0.3 * static_cast<double>(i);
    s.tau_applied()[i] = 0.4 * static_cast<double>(i);
  }
  for (std::size_t i = 0; i < 6; ++i) s.nu()[i] = 0.5 * static_cast<double>(i);
  s.quat() = {0.0, 0.0, 0.0, 1.0};
  for (std::size_t i = 0; i < 7; ++i) s.ee_pose()[i] = 0.6 * static_cast<double>(i);
  s.energy(42.0);
  s.flags(0);
  return s;
}

/// CDR payload of one State on the wire, without the 4-byte encapsulation header (the same
/// convention as ddsperf's "size": what the type serializes to).
inline std::size_t serialized_size() {
  return uvms::State::getCdrSerializedSize(make_sample());
}

/// Fixed-rate pacing with absolute deadlines (no drift: next += period).
class Pacer {
 public:
  explicit Pacer(double rate_hz)
      : period_(std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(1.0 / rate_hz))),
        next_(Clock::now()) {}
  void wait() {
    next_ += period_;
    std::this_thread::sleep_until(next_);
  }

 private:
  Clock::duration period_;
  Clock::time_point next_;
};

/// Round-trip times of the measured samples, and the report.
class Recorder {
 public:
  Recorder(const Options& o, std::string impl) : o_(o), impl_(std::move(impl)) {
    rtt_ns_.reserve(o.count);
  }
  void record(std::uint64_t i, Clock::duration rtt) {
    if (i < o_.warmup) return;
    rtt_ns_.push_back(std::chrono::duration_cast<std::chrono::nanoseconds>(rtt).count());
  }
  void lost(std::uint64_t i) {
    if (i >= o_.warmup) ++lost_;
  }
  void late(std::uint64_t i) {  // a reply of an earlier, already timed-out seq
    if (i >= o_.warmup) ++late_;
  }

  /// Prints one line and writes the JSON file; returns the exit code (1 if nothing measured).
  int report(double elapsed_s) {
    std::vector<std::int64_t> v = rtt_ns_;
    std::sort(v.begin(), v.end());
    auto pct = [&](double p) -> double {  // nearest rank
      if (v.empty()) return std::nan("");
      auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
      rank = std::clamp<std::size_t>(rank, 1, v.size());
      return static_cast<double>(v[rank - 1]) / 1e3;
    };
    double sum = 0;
    for (auto x : v) sum += static_cast<double>(x);
    const double mean = v.empty() ? std::nan("") : sum / static_cast<double>(v.size()) / 1e3;
    nlohmann::json j = {
        {"impl", impl_},
        {"role", "ping"},
        {"domain", o_.domain},
        {"rate_hz", o_.rate_hz},
        {"warmup", o_.warmup},
        {"requested", o_.count},
        {"received", v.size()},
        {"lost", lost_},
        {"late_replies", late_},
        {"sample_bytes", serialized_size()},
        {"sample_bytes_with_encapsulation", serialized_size() + 4},
        {"elapsed_s", elapsed_s},
        {"min_us", pct(0.0001)},
        {"p50_us", pct(50)},
        {"p90_us", pct(90)},
        {"p99_us", pct(99)},
        {"max_us", v.empty() ? std::nan("") : static_cast<double>(v.back()) / 1e3},
        {"mean_us", mean},
    };
    std::printf(
        "%s: %zu round trips (%llu lost) of %zu-byte samples at %.0f Hz: p50 %.1f us  p99 %.1f "
        "us  max %.1f us  mean %.1f us\n",
        impl_.c_str(), v.size(), static_cast<unsigned long long>(lost_), serialized_size(),
        o_.rate_hz, pct(50), pct(99), v.empty() ? 0.0 : static_cast<double>(v.back()) / 1e3,
        mean);
    std::fflush(stdout);
    if (!o_.json.empty()) {
      std::ofstream f(o_.json);
      f << j.dump(2) << "\n";
      if (!f) {
        std::fprintf(stderr, "cannot write %s\n", o_.json.c_str());
        return 2;
      }
    }
    return v.empty() ? 1 : 0;
  }

 private:
  const Options& o_;
  std::string impl_;
  std::vector<std::int64_t> rtt_ns_;
  std::uint64_t lost_ = 0;
  std::uint64_t late_ = 0;
};

inline std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

}  // namespace uvms::bench

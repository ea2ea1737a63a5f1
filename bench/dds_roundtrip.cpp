// uvms-bench-roundtrip: round-trip latency of a uvms/state sample between two processes
// through the project's dds/ layer (Participant, Writer<State>, Reader<State>) on either vendor
// (--vendor), with the QoS profiles of deploy/qos/fastdds_profiles.xml (stream_writer /
// stream_reader).
//
//   uvms-bench-roundtrip --role pong --domain 201 &
//   uvms-bench-roundtrip --role ping --domain 201 --count 10000 --rate-hz 1000 --json out.json
//
// Protocol and statistics: bench/roundtrip_common.hpp. The raw twins are
// bench/raw_fastdds_roundtrip.cpp and bench/raw_cyclone_roundtrip.cpp; bench/dds_roundtrip.sh
// runs them all and ddsperf side by side.

#include <cstdio>
#include <exception>

#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "dds/profiles.hpp"
#include "dds/topics.hpp"
#include "roundtrip_common.hpp"

#include <atomic>
#include <condition_variable>
#include <mutex>

namespace {

uvms::dds::Participant::Options participant(const uvms::bench::Options& o, const char* name) {
  uvms::dds::Participant::Options p{.domain = o.domain,
                                    .vendor = *uvms::dds::parse_vendor(o.vendor),
                                    .profiles_file = o.profiles,
                                    .cyclone_config_file = o.cyclone_config,
                                    .name = name};
  if (!o.security_dir.empty()) {
    p.security_dir = o.security_dir;
    p.security_identity = name;  // bench-ping, bench-pong
  }
  return p;
}

using uvms::bench::Clock;
using uvms::bench::kStopSeq;
using uvms::dds::WaitResult;

constexpr uvms::dds::TopicSpec<uvms::State> kPing{"bench/ping", "stream_writer", "stream_reader",
                                                  "stream_reader_all"};
constexpr uvms::dds::TopicSpec<uvms::State> kPong{"bench/pong", "stream_writer", "stream_reader",
                                                  "stream_reader_all"};

// Pong answers inside the reader's callback (the receive thread), the reception path the
// layer offers for nodes that answer one sample with another.
int run_pong(const uvms::bench::Options& o) {
  uvms::dds::Participant p(participant(o, "bench-pong"));
  uvms::dds::Writer<uvms::State> out(p, kPong);
  std::mutex m;
  std::condition_variable cv;
  bool stop = false;
  std::atomic<std::uint64_t> echoed{0};
  uvms::dds::Reader<uvms::State> in(p, kPing, [&](const uvms::State& s) {
    if (s.seq() == kStopSeq) {
      std::lock_guard lk(m);
      stop = true;
      cv.notify_all();
      return;
    }
    out.write(s);
    ++echoed;
  });
  const auto start = Clock::now();
  auto last_activity = start;
  std::uint64_t seen = 0;
  std::unique_lock lk(m);
  while (!stop) {
    cv.wait_for(lk, std::chrono::milliseconds(200));
    const auto n = echoed.load();
    const double limit = n == 0 ? o.match_timeout_s + o.idle_timeout_s : o.idle_timeout_s;
    if (n != seen) {
      seen = n;
      last_activity = Clock::now();
    } else if (!stop && Clock::now() - last_activity > uvms::bench::seconds(limit)) {
      std::fprintf(stderr, "layer pong: idle, exiting after %llu echoes\n",
                   static_cast<unsigned long long>(n));
      return n == 0 ? 1 : 0;
    }
  }
  std::printf("layer pong: %llu echoes in %.1f s\n", static_cast<unsigned long long>(echoed.load()),
              std::chrono::duration<double>(Clock::now() - start).count());
  return 0;
}

int run_ping(const uvms::bench::Options& o) {
  uvms::dds::Participant p(participant(o, "bench-ping"));
  uvms::dds::Writer<uvms::State> out(p, kPing);
  uvms::dds::Reader<uvms::State> in(p, kPong);
  const auto match = uvms::bench::seconds(o.match_timeout_s);
  if (out.wait_for_readers(1, match) != WaitResult::kReady ||
      in.wait_for_writers(1, match) != WaitResult::kReady) {
    std::fprintf(stderr, "layer ping: no pong matched on domain %d within %.0f s\n", o.domain,
                 o.match_timeout_s);
    return 1;
  }

  uvms::State s = uvms::bench::make_sample();
  uvms::State reply;
  uvms::bench::Recorder rec(o, o.vendor == "cyclonedds" ? "layer-cyclone" : "layer");
  uvms::bench::Pacer pacer(o.rate_hz);
  const auto reply_timeout = std::chrono::duration_cast<Clock::duration>(
      uvms::bench::seconds(o.reply_timeout_s));
  const std::uint64_t total = o.warmup + o.count;
  const auto t_start = Clock::now();
  for (std::uint64_t i = 0; i < total; ++i) {
    pacer.wait();
    s.seq(i);
    const auto t0 = Clock::now();
    out.write(s);
    const auto deadline = t0 + reply_timeout;
    bool got = false;
    for (;;) {
      while (in.take_next(reply)) {
        if (reply.seq() == i) {
          rec.record(i, Clock::now() - t0);
          got = true;
          break;
        }
        rec.late(i);
      }
      const auto now = Clock::now();
      if (got || now >= deadline || in.wait(deadline - now) == WaitResult::kShutdown) break;
    }
    if (!got) rec.lost(i);
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - t_start).count();

  s.seq(kStopSeq);
  out.write(s);
  out.wait_for_acknowledgments(std::chrono::seconds(2));
  return rec.report(elapsed);
}

}  // namespace

int main(int argc, char** argv) {
  uvms::bench::Options o;
  int code = 0;
  if (!uvms::bench::parse(argc, argv, "Round-trip latency through the dds/ layer", false, o,
                          code)) {
    return code;
  }
  if (o.print_size) {
    std::printf("%zu\n", uvms::bench::serialized_size());
    return 0;
  }
  try {
    return o.role == "ping" ? run_ping(o) : run_pong(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-bench-roundtrip: %s\n", e.what());
    return 2;
  }
}

// uvms-bench-roundtrip-raw-cyclone: the round trip of uvms-bench-roundtrip, written straight on
// the Cyclone DDS 0.10 C API with the idlc type uvms_State (no dds/ layer): pong echoes in its
// data-available listener, ping takes the reply in its listener and wakes the measuring thread
// with a condition variable, as the raw Fast DDS twin (bench/raw_fastdds_roundtrip.cpp). The
// QoS are those of the stream_writer / stream_reader profiles (reliable, volatile, keep last
// 1000 / 16, XCDR1); the domain takes deploy/qos/cyclonedds.xml, as the layer does.
//
//   uvms-bench-roundtrip-raw-cyclone --role pong --domain 201 &
//   uvms-bench-roundtrip-raw-cyclone --role ping --domain 201 --count 10000 --json out.json

#include <dds/dds.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>

#include "cyclone/uvms.h"
#include "roundtrip_common.hpp"

namespace {

using uvms::bench::Clock;
using uvms::bench::kStopSeq;

void check(dds_entity_t e, const char* what) {
  if (e < 0) throw std::runtime_error(std::string(what) + ": " + dds_strretcode(e));
}

dds_qos_t* stream_qos(bool writer) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, writer ? 1000 : 16);
  dds_qset_resource_limits(q, writer ? 32000 : 512, 32, writer ? 1000 : 16);
  dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
  return q;
}

// One side: participant, the two topics, the writer; the reader is made with a listener.
struct Side {
  Side(const uvms::bench::Options& o, const char* out_name, const char* in_name) {
    const std::string config = "file://" + std::filesystem::absolute(o.cyclone_config).string();
    check(domain = dds_create_domain(static_cast<dds_domainid_t>(o.domain), config.c_str()),
          "dds_create_domain");
    check(participant =
              dds_create_participant(static_cast<dds_domainid_t>(o.domain), nullptr, nullptr),
          "dds_create_participant");
    check(out_topic = dds_create_topic(participant, &uvms_State_desc, out_name, nullptr, nullptr),
          "dds_create_topic");
    check(in_topic = dds_create_topic(participant, &uvms_State_desc, in_name, nullptr, nullptr),
          "dds_create_topic");
    dds_qos_t* wq = stream_qos(true);
    writer = dds_create_writer(participant, out_topic, wq, nullptr);
    dds_delete_qos(wq);
    check(writer, "dds_create_writer");
  }
  ~Side() { dds_delete(domain); }
  void make_reader(dds_listener_t* l) {
    dds_qos_t* rq = stream_qos(false);
    reader = dds_create_reader(participant, in_topic, rq, l);
    dds_delete_qos(rq);
    check(reader, "dds_create_reader");
  }
  bool wait_matched(double timeout_s) {
    const auto deadline = Clock::now() + uvms::bench::seconds(timeout_s);
    while (Clock::now() < deadline) {
      dds_publication_matched_status_t pm{};
      dds_subscription_matched_status_t sm{};
      dds_get_publication_matched_status(writer, &pm);
      dds_get_subscription_matched_status(reader, &sm);
      if (pm.current_count > 0 && sm.current_count > 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

  dds_entity_t domain = 0, participant = 0, out_topic = 0, in_topic = 0, writer = 0, reader = 0;
};

struct Pong {
  dds_entity_t writer = 0;
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  std::atomic<std::uint64_t> echoed{0};
  uvms_State s{};
};

void pong_on_data(dds_entity_t rd, void* arg) {
  auto* p = static_cast<Pong*>(arg);
  void* samples[1] = {&p->s};
  dds_sample_info_t info;
  while (dds_take(rd, samples, &info, 1, 1) > 0) {
    if (!info.valid_data) continue;
    if (p->s.seq == kStopSeq) {
      {
        std::lock_guard lk(p->m);
        p->done = true;
      }
      p->cv.notify_all();
      return;
    }
    dds_write(p->writer, &p->s);
    ++p->echoed;
  }
}

int run_pong(const uvms::bench::Options& o) {
  Side side(o, "bench/pong", "bench/ping");
  Pong p;
  p.writer = side.writer;
  dds_listener_t* l = dds_create_listener(&p);
  dds_lset_data_available(l, pong_on_data);
  side.make_reader(l);
  dds_delete_listener(l);
  const auto start = Clock::now();
  auto last_activity = start;
  std::uint64_t seen = 0;
  std::unique_lock lk(p.m);
  while (!p.done) {
    p.cv.wait_for(lk, std::chrono::milliseconds(200));
    const auto n = p.echoed.load();
    const double limit = n == 0 ? o.match_timeout_s + o.idle_timeout_s : o.idle_timeout_s;
    if (n != seen) {
      seen = n;
      last_activity = Clock::now();
    } else if (!p.done && Clock::now() - last_activity > uvms::bench::seconds(limit)) {
      std::fprintf(stderr, "raw-cyclone pong: idle, exiting after %llu echoes\n",
                   static_cast<unsigned long long>(n));
      return n == 0 ? 1 : 0;
    }
  }
  std::printf("raw-cyclone pong: %llu echoes in %.1f s\n",
              static_cast<unsigned long long>(p.echoed.load()),
              std::chrono::duration<double>(Clock::now() - start).count());
  return 0;
}

struct Ping {
  std::mutex m;
  std::condition_variable cv;
  std::uint64_t last_seq = kStopSeq;
  uvms_State s{};
};

void ping_on_data(dds_entity_t rd, void* arg) {
  auto* p = static_cast<Ping*>(arg);
  void* samples[1] = {&p->s};
  dds_sample_info_t info;
  bool any = false;
  std::uint64_t seq = 0;
  while (dds_take(rd, samples, &info, 1, 1) > 0) {
    if (!info.valid_data) continue;
    seq = p->s.seq;
    any = true;
  }
  if (!any) return;
  {
    std::lock_guard lk(p->m);
    p->last_seq = seq;
  }
  p->cv.notify_one();
}

int run_ping(const uvms::bench::Options& o) {
  Side side(o, "bench/ping", "bench/pong");
  Ping p;
  dds_listener_t* l = dds_create_listener(&p);
  dds_lset_data_available(l, ping_on_data);
  side.make_reader(l);
  dds_delete_listener(l);
  if (!side.wait_matched(o.match_timeout_s)) {
    std::fprintf(stderr, "raw-cyclone ping: no pong matched on domain %d within %.0f s\n", o.domain,
                 o.match_timeout_s);
    return 1;
  }
  // The same sample as the other binaries, as the idlc struct.
  const uvms::State cpp = uvms::bench::make_sample();
  uvms_State s{};
  s.vehicle = cpp.vehicle();
  s.t_ns = cpp.t_ns();
  std::copy(cpp.q().begin(), cpp.q().end(), s.q);
  std::copy(cpp.dq().begin(), cpp.dq().end(), s.dq);
  std::copy(cpp.ddq().begin(), cpp.ddq().end(), s.ddq);
  std::copy(cpp.nu().begin(), cpp.nu().end(), s.nu);
  std::copy(cpp.quat().begin(), cpp.quat().end(), s.quat);
  std::copy(cpp.tau_applied().begin(), cpp.tau_applied().end(), s.tau_applied);
  std::copy(cpp.ee_pose().begin(), cpp.ee_pose().end(), s.ee_pose);
  s.energy = cpp.energy();
  uvms::bench::Recorder rec(o, "raw-cyclone");
  uvms::bench::Pacer pacer(o.rate_hz);
  const auto reply_timeout =
      std::chrono::duration_cast<Clock::duration>(uvms::bench::seconds(o.reply_timeout_s));
  const std::uint64_t total = o.warmup + o.count;
  const auto t_start = Clock::now();
  for (std::uint64_t i = 0; i < total; ++i) {
    pacer.wait();
    s.seq = i;
    const auto t0 = Clock::now();
    dds_write(side.writer, &s);
    std::unique_lock lk(p.m);
    const bool got = p.cv.wait_until(lk, t0 + reply_timeout, [&] { return p.last_seq == i; });
    const auto t1 = Clock::now();
    lk.unlock();
    if (got) {
      rec.record(i, t1 - t0);
    } else {
      rec.lost(i);
    }
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - t_start).count();
  s.seq = kStopSeq;
  dds_write(side.writer, &s);
  dds_wait_for_acks(side.writer, DDS_SECS(2));
  return rec.report(elapsed);
}

}  // namespace

int main(int argc, char** argv) {
  uvms::bench::Options o;
  int code = 0;
  if (!uvms::bench::parse(argc, argv, "Round-trip latency straight on the Cyclone DDS C API", true,
                          o, code)) {
    return code;
  }
  if (o.print_size) {
    std::printf("%zu\n", uvms::bench::serialized_size());
    return 0;
  }
  try {
    return o.role == "ping" ? run_ping(o) : run_pong(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-bench-roundtrip-raw-cyclone: %s\n", e.what());
    return 2;
  }
}

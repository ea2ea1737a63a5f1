// uvms-recorder: every project topic into one SQLite recording (recorder/bag.hpp).
//
//   reads  every topic of the catalogue (dds/topics.hpp) with its recorder profile: RELIABLE
//          and KEEP_ALL where the writer is reliable, TRANSIENT_LOCAL for gains and health
//   writes FILE (recorder.file, else $UVMS_RUN_DIR/run.db, else ./run.db), uvms/health
//
// The main thread takes every sample with its DDS metadata (writer GUID, sequence number,
// source and reception timestamps), serialises it as on the wire and buffers it; every
// recorder.flush_ms it commits the buffer in one transaction, so a crash or SIGKILL loses at
// most that much. Sequence numbers are checked per writer from 1: a gap (or a late first
// sample) is a lost sample, counted and reported (never silent). A backlog (samples received by DDS
// but not yet taken) above kBacklogWarn puts health in degraded with the figure. On SIGINT/SIGTERM
// it keeps draining until recorder.quiet_ms pass without a sample (the other nodes stop at the same
// time), then commits, marks the file closed and writes its metrics: summary.topics (recorded, lost
// per topic) and summary.recorder (backlog_max, cpu_share).
#include <time.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/profiles.hpp"
#include "node/node.hpp"
#include "recorder/bag.hpp"

using namespace std::chrono_literals;
namespace ud = uvms::dds;
namespace un = uvms::node;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::uint64_t kBacklogWarn = 2000;

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct TopicStats {
  std::uint64_t recorded = 0;
  std::uint64_t gaps = 0;  // missing DDS sequence numbers, per writer
  std::uint64_t writers = 0;
};

class Channel {
 public:
  virtual ~Channel() = default;
  /// Takes every available sample into the bag's buffer; returns how many.
  virtual std::size_t drain(uvms::bag::BagWriter& bag) = 0;
  virtual std::uint64_t unread() = 0;
  virtual std::uint64_t lost() const = 0;
  std::string name;
  TopicStats stats;
};

// A stream's samples from its first on: stream_reader_history asks the writer for what it sent
// before this reader had matched it (deploy/qos/fastdds_profiles.xml); latched topics have
// their own history already.
template <class T>
std::string_view whole_stream_profile(const ud::TopicSpec<T>& spec) {
  return spec.writer_profile == "stream_writer" ? std::string_view("stream_reader_history")
                                                : spec.reader_all_profile;
}

// The recorder takes a topic from its owner and from uvms-bag play (role replay), so that a
// recording played back records again (node/intake.hpp).
uvms::node::WriterRule recorded_rule(std::string_view topic) {
  auto rule = uvms::node::writer_rule(topic);
  if (!rule.roles.empty()) rule.roles.push_back("replay");
  return rule;
}

template <class T>
class TypedChannel : public Channel {
 public:
  TypedChannel(ud::Participant& p, const ud::TopicSpec<T>& spec, std::int64_t topic_id,
               ud::Gate<T> gate)
      : reader_(p, spec, whole_stream_profile(spec), {}, std::move(gate)), topic_id_(topic_id) {
    name = std::string(spec.name);
  }
  std::size_t drain(uvms::bag::BagWriter& bag) override {
    std::size_t n = 0;
    while (reader_.take_next(sample_, meta_)) {
      if (!ud::serialize(sample_, buf_)) continue;  // cannot happen for fixed-size types
      bag.append(topic_id_, meta_.writer, meta_.sequence, meta_.source_ns, meta_.reception_ns,
                 buf_.data(), buf_.size());
      auto [it, fresh] = last_seq_.try_emplace(meta_.writer, meta_.sequence);
      if (meta_.sequence == 0) {
        // The vendor exposes no sequence numbers (Cyclone DDS): no gaps to count; the
        // recording check compares against every writer's own count instead.
        if (fresh) ++stats.writers;
      } else if (fresh) {
        ++stats.writers;
        // A writer's first sequence number is 1: what it wrote before we matched it is lost
        // to the recording too (for the latched topics, superseded in its history).
        stats.gaps += meta_.sequence - 1;
      } else {
        if (meta_.sequence > it->second + 1) stats.gaps += meta_.sequence - it->second - 1;
        it->second = std::max(it->second, meta_.sequence);
      }
      ++stats.recorded;
      ++n;
    }
    return n;
  }
  std::uint64_t unread() override { return reader_.unread(); }
  std::uint64_t lost() const override { return reader_.lost(); }

 private:
  ud::Reader<T> reader_;
  std::int64_t topic_id_;
  T sample_{};
  ud::SampleMeta meta_;
  std::vector<std::uint8_t> buf_;
  std::map<std::array<std::uint8_t, 16>, std::uint64_t> last_seq_;
};

fs::path recording_path(const uvms::config::Scenario& s) {
  if (!s.recorder.file.empty()) return s.recorder.file;
  if (const char* dir = std::getenv("UVMS_RUN_DIR"); dir && *dir) return fs::path(dir) / "run.db";
  return "run.db";
}

std::string read_text(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

int run(un::NodeRuntime& rt) {
  const auto& s = rt.scenario();
  const fs::path file = recording_path(s);
  uvms::bag::BagWriter bag(file);
  bag.set_meta("scenario", read_text(rt.args().scenario));
  bag.set_meta("scenario_file", rt.args().scenario.string());
  bag.set_meta("domain", std::to_string(rt.domain()));
  bag.set_meta("vendor", std::string(ud::vendor_name(rt.participant().options().vendor)));
  bag.set_meta("flush_ms", std::to_string(s.recorder.flush_ms));

  std::vector<std::unique_ptr<Channel>> channels;
  ud::for_each_topic([&](const auto& spec) {
    using T = typename std::decay_t<decltype(spec)>::Type;
    const std::string type(uvms::msg::TypeTraits<T>::kName);
    bag.add_type(type, std::string(uvms::msg::kIdlText));
    const std::int64_t id =
        bag.add_topic(std::string(spec.name), type, std::string(spec.reader_all_profile));
    channels.push_back(std::make_unique<TypedChannel<T>>(
        rt.participant(), spec, id, rt.intake().gate(spec, recorded_rule(spec.name))));
  });
  rt.health().set_state(uvms::NODE_RUNNING, "recording to " + file.string());

  const auto flush_every = std::chrono::milliseconds(s.recorder.flush_ms);
  const auto quiet = std::chrono::milliseconds(s.recorder.quiet_ms);
  auto last_flush = Clock::now();
  auto last_sample = Clock::now();
  std::uint64_t backlog_max = 0, flushes = 0;
  double flush_ms_max = 0;
  bool behind = false;
  const double cpu0 = cpu_seconds();
  const auto wall0 = Clock::now();
  std::optional<Clock::time_point> stop_at;
  for (;;) {
    std::size_t got = 0;
    for (auto& c : channels) got += c->drain(bag);
    const auto now = Clock::now();
    if (got > 0) last_sample = now;
    std::uint64_t backlog = bag.pending();
    for (auto& c : channels) backlog += c->unread();
    backlog_max = std::max(backlog_max, backlog);
    rt.health().backlog = backlog;
    if (backlog > kBacklogWarn && !behind) {
      behind = true;
      rt.health().set_state(uvms::NODE_DEGRADED,
                            "recorder falling behind: backlog " + std::to_string(backlog));
    } else if (behind && backlog < kBacklogWarn / 4) {
      behind = false;
      rt.health().set_state(uvms::NODE_RUNNING, "recording to " + file.string());
    }
    if (now - last_flush >= flush_every) {
      const auto t0 = Clock::now();
      if (bag.flush() > 0) ++flushes;
      flush_ms_max = std::max(flush_ms_max,
                              std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      last_flush = Clock::now();
    }
    if (rt.stop_requested()) {
      if (!stop_at) stop_at = now;
      // Drain what the stopping nodes still send, then close (at most 5 s).
      if (now - last_sample >= quiet || now - *stop_at > 5s) break;
    }
    if (got == 0) std::this_thread::sleep_for(1ms);
  }
  for (auto& c : channels) c->drain(bag);
  bag.flush();
  const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
  const double cpu_share = wall > 0 ? (cpu_seconds() - cpu0) / wall : 0.0;

  auto& m = rt.metrics();
  auto& sum = m["summary"];
  std::uint64_t lost_total = 0;
  for (const auto& c : channels) {
    const std::uint64_t lost = c->stats.gaps + c->lost();
    lost_total += lost;
    sum["topics"][c->name] = {
        {"recorded", c->stats.recorded}, {"lost", lost}, {"writers", c->stats.writers}};
  }
  sum["recorder"] = {{"file", file.string()},
                     {"backlog_max", backlog_max},
                     {"cpu_share", cpu_share},
                     {"rows", bag.rows_written()},
                     {"payload_bytes", bag.bytes_written()},
                     {"lost", lost_total},
                     {"flushes", flushes},
                     {"flush_ms_max", flush_ms_max}};
  bag.set_meta("recorder_lost", std::to_string(lost_total));
  bag.set_meta("recorder_backlog_max", std::to_string(backlog_max));
  bag.set_meta("closed", "true");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return un::run_node(
      argc, argv,
      {.name = "recorder",
       .about = "uvms-recorder: records every uvms/* topic into one SQLite file "
                "(recorder.file, else $UVMS_RUN_DIR/run.db); read it with uvms-bag"},
      run);
}

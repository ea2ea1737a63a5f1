// uvms-bag over recordings written here with BagWriter: info figures, CSV export, diff, bad
// input through the built executable, and play to a reader on a private DDS domain.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/fields.hpp"
#include "recorder/bag.hpp"
#include "recorder/bag_tools.hpp"
#include "tests/support/fill.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace ub = uvms::bag;
namespace ud = uvms::dds;
namespace ut = uvms::testing;
namespace fs = std::filesystem;

namespace {

constexpr std::int64_t kBaseNs = 1'700'000'000'000'000'000;
constexpr std::int64_t kMs = 1'000'000;

std::array<std::uint8_t, 16> guid(std::uint8_t n) {
  std::array<std::uint8_t, 16> g{};
  g.fill(0xab);
  g[15] = n;
  return g;
}

template <class T>
std::vector<std::uint8_t> bytes(const T& sample) {
  std::vector<std::uint8_t> out;
  EXPECT_TRUE(ud::serialize(sample, out));
  return out;
}

template <class T>
std::string column(const T& sample, const std::string& name) {
  std::string out;
  ud::for_each_column(sample, [&](const std::string& n, std::string_view v) {
    if (n == name) out = v;
  });
  return out;
}

template <class T>
std::int64_t add_topic(ub::BagWriter& w, const ud::TopicSpec<T>& spec) {
  return w.add_topic(std::string(spec.name), std::string(uvms::msg::TypeTraits<T>::kName),
                     std::string(spec.reader_all_profile));
}

uvms::State state_sample(std::uint64_t k) {
  uvms::State s;
  ut::fill_distinct(s, k);
  s.vehicle(0);  // one instance: the fill would make every sample its own
  s.seq(k);
  s.state_seq(k);
  return s;
}

// The mixed recording: uvms/state seq 1..50 without 20 (one gap), uvms/command seq 1..30
// with seq 5 twice (one duplicate), uvms/gains from two writers (instances 0 and 1),
// uvms/health. `change_state` (if set) edits the state sample of that seq; `swap_gains`
// interleaves the two gains writers the other way round.
struct MixedOptions {
  std::optional<std::uint64_t> change_state = std::nullopt;
  bool swap_gains = false;
  std::string health_text = "ok";
  bool closed = true;
};

void write_mixed(const fs::path& path, const MixedOptions& o = {}) {
  ub::BagWriter w(path);
  w.set_meta("scenario", "# resolved\nname: bag-test\nclock: lockstep\nmodel:\n  name: other\n");
  w.add_type("uvms::State", "struct State {};");
  const auto state = add_topic(w, ud::topics::kState);
  const auto command = add_topic(w, ud::topics::kCommand);
  const auto gains = add_topic(w, ud::topics::kGains);
  const auto health = add_topic(w, ud::topics::kHealth);
  std::int64_t t = kBaseNs;
  auto put = [&](std::int64_t topic, std::uint8_t writer, std::uint64_t seq,
                 const std::vector<std::uint8_t>& p) {
    w.append(topic, guid(writer), seq, t - 100, t, p.data(), p.size());
    t += kMs;
  };
  for (std::uint64_t k = 1; k <= 50; ++k) {
    if (k != 20) {
      uvms::State s = state_sample(k);
      if (k == 10) s.energy(12.5);
      if (o.change_state && *o.change_state == k) s.energy(s.energy() + 1.0);
      put(state, 1, k, bytes(s));
    }
    if (k <= 30) {
      uvms::Command c;
      ut::fill_distinct(c, 100 + k);
      c.vehicle(0);
      c.seq(k);
      put(command, 2, k, bytes(c));
      if (k == 5) put(command, 2, k, bytes(c));
    }
    if (k % 10 == 0) {
      for (std::uint32_t i = 0; i < 2; ++i) {
        const std::uint32_t inst = o.swap_gains ? 1 - i : i;
        uvms::Gains g;
        ut::fill_distinct(g, 1000 + k * 2 + inst);
        g.vehicle(0);
        g.instance(inst);
        g.seq(k / 10);
        put(gains, static_cast<std::uint8_t>(3 + inst), k / 10, bytes(g));
      }
    }
    if (k % 25 == 0) {
      uvms::Health h;  // set by hand: fill_distinct's string fill trips GCC 12's -Wrestrict
      h.vehicle(0);
      h.seq(k / 25);
      h.t_ns(static_cast<std::int64_t>(k) * kMs);
      h.pid(4242);
      h.node("plant");
      h.text(o.health_text + std::to_string(k));
      put(health, 5, k / 25, bytes(h));
    }
  }
  w.flush();
  if (o.closed) w.set_meta("closed", "true");
}

// n uvms/state samples, period_ns apart in receive time.
void write_state_stream(const fs::path& path, std::uint64_t n, std::int64_t period_ns) {
  ub::BagWriter w(path);
  const auto state = add_topic(w, ud::topics::kState);
  for (std::uint64_t k = 1; k <= n; ++k) {
    const auto p = bytes(state_sample(k));
    const std::int64_t t = kBaseNs + static_cast<std::int64_t>(k) * period_ns;
    w.append(state, guid(1), k, t, t, p.data(), p.size());
    if (k % 500 == 0) w.flush();
  }
  w.flush();
  w.set_meta("closed", "true");
}

std::vector<std::vector<std::uint8_t>> payloads(const fs::path& path) {
  ub::BagReader r(path);
  std::vector<std::vector<std::uint8_t>> out;
  r.for_each(std::nullopt, [&](const ub::Row& row) {
    out.push_back(row.payload);
    return true;
  });
  return out;
}

struct Run {
  int code = -1;
  std::string output;  // stdout and stderr
};

Run run_bag(const std::vector<std::string>& args, const fs::path& dir) {
  static int n = 0;
  const auto log = dir / ("uvms-bag-" + std::to_string(n++) + ".log");
  std::vector<std::string> argv{(ut::bin_dir() / "uvms-bag").string()};
  argv.insert(argv.end(), args.begin(), args.end());
  ut::ChildProcess child(argv, log);
  const auto status = child.wait(60s);
  Run r;
  r.output = ut::read_file(log);
  if (status && WIFEXITED(*status)) r.code = WEXITSTATUS(*status);
  return r;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  return out;
}

// A bad-input run: exit 2 and exactly one line, "uvms-bag: FILE: ...".
void expect_one_line_error(const Run& r, const std::string& file, const std::string& what) {
  EXPECT_EQ(r.code, 2) << r.output;
  const auto lines = split_lines(r.output);
  ASSERT_EQ(lines.size(), 1u) << r.output;
  EXPECT_EQ(lines[0].rfind("uvms-bag: " + file, 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find(what), std::string::npos) << lines[0];
}

}  // namespace

// ---- in-process ------------------------------------------------------------------------

TEST(BagLibrary, ScenarioNameIsTheTopLevelNameLine) {
  EXPECT_EQ(ub::scenario_name("clock: x\nname: grasp   # the run\n"), "grasp");
  EXPECT_EQ(ub::scenario_name("model:\n  name: inner\nname: \"quoted\"\n"), "quoted");
  EXPECT_EQ(ub::scenario_name("model:\n  name: inner\n"), std::nullopt);
}

TEST(BagLibrary, SummaryCountsSamplesWritersGapsAndDuplicates) {
  const auto dir = ut::fresh_dir("bag-summary");
  write_mixed(dir / "run.db", {.closed = false});
  const auto s = ub::summarize(ub::BagReader(dir / "run.db"));
  EXPECT_FALSE(s.closed);
  EXPECT_EQ(s.scenario, "bag-test");
  ASSERT_EQ(s.topics.size(), 4u);
  EXPECT_EQ(s.topics[0].name, "uvms/state");
  EXPECT_EQ(s.topics[0].samples, 49u);
  ASSERT_EQ(s.topics[0].writers.size(), 1u);
  EXPECT_EQ(s.topics[0].writers[0].gaps, 1u);
  EXPECT_EQ(s.topics[0].writers[0].duplicates, 0u);
  EXPECT_EQ(s.topics[1].samples, 31u);
  EXPECT_EQ(s.topics[1].writers[0].duplicates, 1u);
  EXPECT_EQ(s.topics[1].writers[0].gaps, 0u);
  EXPECT_EQ(s.topics[2].writers.size(), 2u);
  EXPECT_EQ(s.samples, 49u + 31u + 10u + 2u);
  EXPECT_EQ(s.last_ns - s.first_ns, static_cast<std::int64_t>(s.samples - 1) * kMs);
}

TEST(BagLibrary, DiffComparesPerInstanceAndIgnoresHealthByDefault) {
  const auto dir = ut::fresh_dir("bag-difflib");
  write_mixed(dir / "a.db");
  write_mixed(dir / "b.db", {.swap_gains = true, .health_text = "other"});
  const ub::BagReader a(dir / "a.db"), b(dir / "b.db");
  const auto d = ub::diff(a, b);
  EXPECT_TRUE(d.identical()) << d.text();
  EXPECT_EQ(d.text().find("uvms/health"), std::string::npos) << d.text();
  // Named explicitly, health is compared (and differs in its text).
  const auto h = ub::diff(a, b, {"uvms/health"});
  ASSERT_EQ(h.topics.size(), 1u);
  EXPECT_FALSE(h.identical());
  EXPECT_EQ(h.topics[0].index, 0u);
  EXPECT_EQ(h.topics[0].fields, std::vector<std::string>{"text"});
  // Topics recorded in only one file are reported, and count as a difference.
  write_state_stream(dir / "state_only.db", 49, kMs);
  const auto one = ub::diff(a, ub::BagReader(dir / "state_only.db"));
  EXPECT_FALSE(one.identical());
  EXPECT_NE(one.text().find("uvms/command: only in A"), std::string::npos) << one.text();
  EXPECT_NE(one.text().find("uvms/gains: only in A"), std::string::npos) << one.text();
}

TEST(BagLibrary, APayloadThatDoesNotDeserializeNamesTopicAndRow) {
  const auto dir = ut::fresh_dir("bag-badpayload");
  {
    ub::BagWriter w(dir / "run.db");
    const auto t = add_topic(w, ud::topics::kState);
    const auto good = bytes(state_sample(1));
    w.append(t, guid(1), 1, kBaseNs, kBaseNs, good.data(), good.size());
    w.append(t, guid(1), 2, kBaseNs, kBaseNs, good.data(), good.size() / 2);
  }
  const ub::BagReader r(dir / "run.db");
  try {
    ub::export_csv(r, dir / "csv");
    FAIL() << "export accepted a truncated payload";
  } catch (const ub::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("uvms/state row 2"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

// ---- the executable --------------------------------------------------------------------

TEST(BagCli, InfoJsonReportsCountsWritersAndGaps) {
  const auto dir = ut::fresh_dir("bag-info");
  write_mixed(dir / "run.db");
  const auto r = run_bag({"info", (dir / "run.db").string(), "--json"}, dir);
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["format"], ub::kFormat);
  EXPECT_EQ(j["closed"], true);
  EXPECT_EQ(j["scenario"], "bag-test");
  EXPECT_NEAR(j["duration_s"].get<double>(), 0.091, 1e-9);  // 92 samples 1 ms apart
  std::map<std::string, nlohmann::json> topics;
  for (const auto& t : j["topics"]) topics[t["name"]] = t;
  ASSERT_EQ(topics.size(), 4u);
  const auto& st = topics["uvms/state"];
  EXPECT_EQ(st["type"], "uvms::State");
  EXPECT_EQ(st["qos"], "stream_reader_all");
  EXPECT_EQ(st["samples"], 49);
  ASSERT_EQ(st["writers"].size(), 1u);
  EXPECT_EQ(st["writers"][0]["count"], 49);
  EXPECT_EQ(st["writers"][0]["first_seq"], 1);
  EXPECT_EQ(st["writers"][0]["last_seq"], 50);
  EXPECT_EQ(st["writers"][0]["gaps"], 1);
  EXPECT_EQ(st["writers"][0]["duplicates"], 0);
  EXPECT_EQ(st["writers"][0]["guid"], ub::writer_hex(guid(1)));
  EXPECT_EQ(topics["uvms/command"]["samples"], 31);
  EXPECT_EQ(topics["uvms/command"]["writers"][0]["duplicates"], 1);
  EXPECT_EQ(topics["uvms/command"]["writers"][0]["gaps"], 0);
  EXPECT_EQ(topics["uvms/gains"]["writers"].size(), 2u);
  EXPECT_EQ(topics["uvms/gains"]["samples"], 10);
  EXPECT_EQ(topics["uvms/health"]["samples"], 2);
  EXPECT_EQ(j["samples"], 92);
  EXPECT_GT(j["file_bytes"].get<std::uint64_t>(), j["payload_bytes"].get<std::uint64_t>());

  const auto text = run_bag({"info", (dir / "run.db").string()}, dir);
  ASSERT_EQ(text.code, 0) << text.output;
  EXPECT_NE(text.output.find("bag-test"), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("gaps 1"), std::string::npos) << text.output;
}

TEST(BagCli, ExportWritesOneCsvPerTopicWithAColumnPerField) {
  const auto dir = ut::fresh_dir("bag-export");
  write_mixed(dir / "run.db");
  const auto csv = dir / "csv";
  const auto r = run_bag({"export", (dir / "run.db").string(), "--csv", csv.string()}, dir);
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f :
       {"uvms_state.csv", "uvms_command.csv", "uvms_gains.csv", "uvms_health.csv"}) {
    EXPECT_TRUE(fs::exists(csv / f)) << f;
  }
  const auto lines = split_lines(ut::read_file(csv / "uvms_state.csv"));
  ASSERT_EQ(lines.size(), 1u + 49u);
  const auto header = split_csv(lines[0]);
  std::vector<std::string> expected{"recv_ns", "source_ns", "writer_seq"};
  ud::for_each_column(uvms::State{},
                      [&](const std::string& n, std::string_view) { expected.push_back(n); });
  EXPECT_EQ(header, expected);
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  ASSERT_LT(col("energy"), header.size());
  ASSERT_LT(col("q[5]"), header.size());
  // Row 10 (seq 10) has energy 12.5; row 25 is seq 26 (seq 20 is missing).
  const auto row10 = split_csv(lines[10]);
  ASSERT_EQ(row10.size(), header.size());
  EXPECT_EQ(row10[col("energy")], "12.5");
  EXPECT_EQ(row10[col("writer_seq")], "10");
  const auto row25 = split_csv(lines[25]);
  EXPECT_EQ(row25[col("writer_seq")], "26");
  EXPECT_EQ(row25[col("seq")], "26");
  EXPECT_EQ(row25[col("q[5]")], column(state_sample(26), "q[5]"));
  EXPECT_EQ(split_lines(ut::read_file(csv / "uvms_command.csv")).size(), 1u + 31u);

  // --topics limits the export.
  const auto only = dir / "only";
  ASSERT_EQ(run_bag({"export", (dir / "run.db").string(), "--csv", only.string(), "--topics",
                     "uvms/gains"},
                    dir)
                .code,
            0);
  EXPECT_TRUE(fs::exists(only / "uvms_gains.csv"));
  EXPECT_FALSE(fs::exists(only / "uvms_state.csv"));
}

TEST(BagCli, DiffOfACopyIsIdenticalAndAChangedFieldIsReported) {
  const auto dir = ut::fresh_dir("bag-diff");
  write_mixed(dir / "a.db");
  fs::copy_file(dir / "a.db", dir / "copy.db");
  write_mixed(dir / "b.db", {.change_state = 33});
  const auto same = run_bag({"diff", (dir / "a.db").string(), (dir / "copy.db").string()}, dir);
  EXPECT_EQ(same.code, 0) << same.output;
  EXPECT_NE(same.output.find("uvms/state: identical (49 samples)"), std::string::npos)
      << same.output;
  EXPECT_EQ(same.output.find("uvms/health"), std::string::npos) << same.output;

  const auto changed = run_bag({"diff", (dir / "a.db").string(), (dir / "b.db").string()}, dir);
  EXPECT_EQ(changed.code, 1) << changed.output;
  // seq 33 is the 32nd state sample (seq 20 is missing): index 31.
  EXPECT_NE(changed.output.find("uvms/state: first difference at index 31"), std::string::npos)
      << changed.output;
  EXPECT_NE(changed.output.find("A energy: " + column(state_sample(33), "energy")),
            std::string::npos)
      << changed.output;
  EXPECT_NE(changed.output.find("B energy: "), std::string::npos) << changed.output;
  EXPECT_NE(changed.output.find("uvms/command: identical"), std::string::npos) << changed.output;
  // Only the changed field is listed.
  EXPECT_EQ(changed.output.find("A q:"), std::string::npos) << changed.output;

  // Limited to an unchanged topic, the recordings agree.
  EXPECT_EQ(run_bag({"diff", (dir / "a.db").string(), (dir / "b.db").string(), "--topics",
                     "uvms/command,uvms/gains"},
                    dir)
                .code,
            0);
}

TEST(BagCli, BadInputGetsAOneLineErrorAndExit2) {
  const auto dir = ut::fresh_dir("bag-bad");
  const auto text = dir / "notes.txt";
  { std::ofstream(text) << "this is not a recording\nat all\n"; }
  expect_one_line_error(run_bag({"info", text.string()}, dir), text.string(),
                        "not a uvms recording");
  expect_one_line_error(run_bag({"export", text.string(), "--csv", (dir / "x").string()}, dir),
                        text.string(), "not a uvms recording");

  // A real recording cut to half its size.
  write_state_stream(dir / "full.db", 2000, kMs);
  const auto cut = dir / "cut.db";
  fs::copy_file(dir / "full.db", cut);
  fs::resize_file(cut, fs::file_size(cut) / 2);
  expect_one_line_error(run_bag({"info", cut.string()}, dir), cut.string(), "truncated");
  expect_one_line_error(run_bag({"export", cut.string(), "--csv", (dir / "y").string()}, dir),
                        cut.string(), "truncated");

  const auto full = (dir / "full.db").string();
  expect_one_line_error(
      run_bag({"export", full, "--csv", (dir / "z").string(), "--topics", "uvms/nope"}, dir), full,
      "no topic 'uvms/nope'");
  expect_one_line_error(run_bag({"play", full, "--topics", "uvms/nope", "--domain", "199"}, dir),
                        full, "no topic 'uvms/nope'");
  expect_one_line_error(run_bag({"info", (dir / "missing.db").string()}, dir),
                        (dir / "missing.db").string(), "no such recording");

  // Bad arguments: one line too.
  const auto args = run_bag({"play", full, "--rate", "-1"}, dir);
  EXPECT_EQ(args.code, 2) << args.output;
  EXPECT_EQ(split_lines(args.output).size(), 1u) << args.output;
}

// ---- play ------------------------------------------------------------------------------

namespace {

struct Received {
  std::vector<uvms::State> samples;
  std::vector<std::int64_t> reception_ns;
};

// Plays path with the given extra arguments to a reader_all reader of this process.
Received play_to_reader(const fs::path& path, const std::vector<std::string>& extra,
                        std::size_t expected, const fs::path& dir) {
  ut::DomainLease lease;
  ud::Participant p(ut::participant_options(lease.domain(), "bag_test"));
  ud::Reader<uvms::State> reader(p, ud::topics::kState, ud::topics::kState.reader_all_profile);
  std::vector<std::string> argv{(ut::bin_dir() / "uvms-bag").string(),
                                "play",
                                path.string(),
                                "--domain",
                                std::to_string(lease.domain()),
                                "--profiles",
                                ut::profiles_file().string()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  const auto log = dir / "play.log";
  ut::ChildProcess player(argv, log);
  Received got;
  uvms::State s;
  ud::SampleMeta meta;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (got.samples.size() < expected && std::chrono::steady_clock::now() < deadline) {
    if (reader.wait(200ms) != ud::WaitResult::kReady) continue;
    while (reader.take_next(s, meta)) {
      got.samples.push_back(s);
      got.reception_ns.push_back(meta.reception_ns);
    }
  }
  const auto status = player.wait(20s);
  EXPECT_TRUE(status && WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << ut::read_file(log);
  EXPECT_EQ(reader.lost(), 0u);
  return got;
}

}  // namespace

TEST(BagPlay, RateZeroDeliversEverySampleInOrder) {
  const auto dir = ut::fresh_dir("bag-play0");
  constexpr std::size_t kCount = 2000;
  write_state_stream(dir / "run.db", kCount, kMs);
  const auto recorded = payloads(dir / "run.db");
  const auto t0 = std::chrono::steady_clock::now();
  const auto got = play_to_reader(dir / "run.db", {"--rate", "0"}, kCount, dir);
  ASSERT_EQ(got.samples.size(), kCount);
  std::size_t mismatched = 0;
  for (std::size_t i = 0; i < kCount; ++i) {
    if (bytes(got.samples[i]) != recorded[i]) ++mismatched;
  }
  EXPECT_EQ(mismatched, 0u);
  // As fast as possible: well under the recording's 2 s (plus discovery).
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
}

TEST(BagPlay, RateOneKeepsTheRecordedTimingWithin1msAtP99) {
  const auto dir = ut::fresh_dir("bag-play1");
  constexpr std::size_t kCount = 2000;  // 2 s at 1 kHz
  write_state_stream(dir / "run.db", kCount, kMs);
  const auto got = play_to_reader(dir / "run.db", {"--rate", "1"}, kCount, dir);
  ASSERT_EQ(got.samples.size(), kCount);
  for (std::size_t i = 0; i < kCount; ++i) ASSERT_EQ(got.samples[i].seq(), i + 1);
  std::vector<std::int64_t> error_ns;
  for (std::size_t i = 1; i < kCount; ++i) {
    error_ns.push_back(std::abs(got.reception_ns[i] - got.reception_ns[i - 1] - kMs));
  }
  std::sort(error_ns.begin(), error_ns.end());
  const auto p99 = error_ns[error_ns.size() * 99 / 100];
  EXPECT_LT(p99, kMs) << "p99 inter-arrival error " << p99 << " ns, max " << error_ns.back();
  // And the whole play spans the recording's duration (not faster, not slower).
  const auto span = got.reception_ns.back() - got.reception_ns.front();
  EXPECT_NEAR(static_cast<double>(span), static_cast<double>((kCount - 1) * kMs), 50.0 * kMs);
}

TEST(BagPlay, StartSkipsTheFirstSeconds) {
  const auto dir = ut::fresh_dir("bag-start");
  write_state_stream(dir / "run.db", 2000, kMs);
  // Receive times are k ms after the base: 1.5 s after the first (k = 1) is k = 1501.
  const auto got = play_to_reader(dir / "run.db", {"--rate", "0", "--start", "1.5"}, 500, dir);
  ASSERT_EQ(got.samples.size(), 500u);
  EXPECT_EQ(got.samples.front().seq(), 1501u);
  EXPECT_EQ(got.samples.back().seq(), 2000u);
}

TEST(BagPlay, RateZeroDeliversEveryTopicIncludingTheLatchedOnes) {
  const auto dir = ut::fresh_dir("bag-playmix");
  write_mixed(dir / "run.db");
  ut::DomainLease lease;
  ud::Participant p(ut::participant_options(lease.domain(), "bag_test"));
  // Per topic: the received samples, serialized again.
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> got;
  std::mutex m;
  auto on = [&](const char* topic) {
    return [&, topic](const auto& s) {
      std::lock_guard lk(m);
      got[topic].push_back(bytes(s));
    };
  };
  using ud::topics::kCommand, ud::topics::kGains, ud::topics::kHealth, ud::topics::kState;
  ud::Reader<uvms::State> rs(p, kState, on("uvms/state"), kState.reader_all_profile);
  ud::Reader<uvms::Command> rc(p, kCommand, on("uvms/command"), kCommand.reader_all_profile);
  ud::Reader<uvms::Gains> rg(p, kGains, on("uvms/gains"), kGains.reader_all_profile);
  ud::Reader<uvms::Health> rh(p, kHealth, on("uvms/health"), kHealth.reader_all_profile);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r =
      run_bag({"play", (dir / "run.db").string(), "--rate", "0", "--domain",
               std::to_string(lease.domain()), "--profiles", ut::profiles_file().string()},
              dir);
  ASSERT_EQ(r.code, 0) << r.output;
  const auto played_in = std::chrono::steady_clock::now() - t0;
  std::this_thread::sleep_for(200ms);  // the callbacks may still be running
  const ub::BagReader bag(dir / "run.db");
  std::lock_guard lk(m);
  for (const auto& t : bag.topics()) {
    std::vector<std::vector<std::uint8_t>> recorded;
    bag.for_each(t.id, [&](const ub::Row& row) {
      recorded.push_back(row.payload);
      return true;
    });
    EXPECT_EQ(got[t.name].size(), recorded.size()) << t.name;
    EXPECT_TRUE(got[t.name] == recorded) << t.name << ": payloads or order differ";
  }
  // Each latched sample waits for its acknowledgement: still quick.
  EXPECT_LT(played_in, 10s);
}

TEST(BagPlay, SigintStopsALoopingPlayCleanly) {
  const auto dir = ut::fresh_dir("bag-sigint");
  write_state_stream(dir / "run.db", 500, kMs);
  ut::DomainLease lease;
  const auto log = dir / "play.log";
  ut::ChildProcess player(
      {(ut::bin_dir() / "uvms-bag").string(), "play", (dir / "run.db").string(), "--loop", "--wait",
       "0", "--domain", std::to_string(lease.domain()), "--profiles", ut::profiles_file().string()},
      log);
  std::this_thread::sleep_for(1500ms);  // into the second pass
  ASSERT_TRUE(player.running()) << ut::read_file(log);
  player.signal(SIGINT);
  const auto status = player.wait(5s);
  ASSERT_TRUE(status.has_value()) << "still running 5 s after SIGINT";
  EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << ut::read_file(log);
  EXPECT_NE(ut::read_file(log).find("stopped by signal"), std::string::npos) << ut::read_file(log);
}

TEST(BagCli, PlotExportsTheCsvsAndRunsTheScript) {
  const auto dir = ut::fresh_dir("bag-plot");
  write_mixed(dir / "run.db");
  const ub::BagReader bag(dir / "run.db");
  // A stand-in script: lists the CSVs it was given into OUT/seen.txt.
  const auto script = dir / "plots.py";
  {
    std::ofstream(script) << "import os, sys\n"
                             "csv, out = sys.argv[1], sys.argv[2]\n"
                             "open(os.path.join(out, 'seen.txt'), 'w').write("
                             "'\\n'.join(sorted(os.listdir(csv))))\n";
  }
  ub::plot(bag, dir / "out", script);
  EXPECT_EQ(ut::read_file(dir / "out/seen.txt"),
            "uvms_command.csv\nuvms_gains.csv\nuvms_health.csv\nuvms_state.csv");
  { std::ofstream(dir / "fail.py") << "import sys\nsys.exit(3)\n"; }
  try {
    ub::plot(bag, dir / "out2", dir / "fail.py");
    FAIL() << "a failing script was not reported";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("exit status 3"), std::string::npos) << e.what();
  }
  try {
    ub::plot(bag, dir / "out3", dir / "missing.py");
    FAIL() << "a missing script was not reported";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("plot script not found"), std::string::npos) << e.what();
  }
}

// uvms-recorder in a real run (DESIGN.md section 8, issue 6): every sample of every writer is
// recorded (DDS sequence numbers checked per writer), the writers' own counters agree, and a
// SIGKILLed recorder leaves a readable file holding everything up to its flush bound.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "dds/endpoint.hpp"
#include "recorder/bag.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace ut = uvms::testing;
namespace ud = uvms::dds;

namespace {

struct RunResult {
  int compose_exit = -1;
  nlohmann::json summary;
  fs::path dir;
  std::map<std::uint64_t, std::int64_t> state_seen_ns;  // plant seq -> this test's reception time
  bool killed = false;
  std::int64_t kill_ns = 0;
};

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// The grasp scenario through uvms-compose (recorder included) on a private domain.
RunResult run(const std::string& tag, const std::vector<std::string>& sets,
              std::optional<std::uint64_t> kill_recorder_at = std::nullopt) {
  ut::DomainLease lease;
  RunResult r;
  r.dir = ut::fresh_dir(tag) / "run";
  ud::Participant p(ut::participant_options(lease.domain(), "recording-test"));
  ud::Reader<uvms::State> states(p, ud::topics::kState, ud::topics::kState.reader_all_profile);
  // The optimiser waits for as many gains readers as the plant waits for state readers.
  ud::Reader<uvms::Gains> gains(p, ud::topics::kGains, ud::topics::kGains.reader_all_profile);
  std::vector<std::string> argv{(ut::bin_dir() / "uvms-compose").string(), "up",
                                (ut::source_dir() / "deploy/scenarios/grasp.yaml").string(),
                                "--out", r.dir.string(), "--domain", std::to_string(lease.domain()),
                                "--quiet", "--set", "plant.extra_state_readers=1",
                                "--set", "recorder.plots=false",
                                "--set", "dds.vendor=" + ut::test_vendor_name()};
  for (const auto& s : sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  ut::ChildProcess compose(argv, r.dir.parent_path() / "compose.log");
  const auto deadline = std::chrono::steady_clock::now() + 240s;
  std::optional<int> status;
  uvms::State st;
  ud::SampleMeta meta;
  while (!status && std::chrono::steady_clock::now() < deadline) {
    while (states.take_next(st, meta)) {
      r.state_seen_ns[st.seq()] = meta.reception_ns;
      if (kill_recorder_at && !r.killed && st.seq() >= *kill_recorder_at) {
        const auto pids = ut::processes_matching((r.dir / "metrics" / "recorder.json").string());
        EXPECT_EQ(pids.size(), 1u);
        r.kill_ns = now_ns();
        for (pid_t pid : pids) ::kill(pid, SIGKILL);
        r.killed = !pids.empty();
      }
    }
    gains.take_all([](const uvms::Gains&) {});
    status = compose.wait(0ms);
    if (!status) states.wait(20ms);
  }
  if (status && WIFEXITED(*status)) r.compose_exit = WEXITSTATUS(*status);
  std::ifstream f(r.dir / "summary.json");
  if (f) r.summary = nlohmann::json::parse(f);
  return r;
}

std::uint64_t num(const nlohmann::json& j, const std::string& topic, const std::string& key) {
  if (!j.contains("topics") || !j["topics"].contains(topic)) return ~0ull;
  return j["topics"][topic].value(key, ~0ull);
}

}  // namespace

// Realtime, every 1 kHz topic, 20 s: nothing lost, and the file holds, per writer, the DDS
// sequence numbers 1..N without a gap, N = what that writer says it published.
TEST(Recording, RealtimeGraspIsRecordedCompletelyAndAgreesWithThePublishers) {
  const RunResult r = run("recording-realtime", {"clock=realtime", "duration_s=20"});
  ASSERT_EQ(r.compose_exit, 0) << ut::read_file(r.dir.parent_path() / "compose.log");
  const auto& s = r.summary;
  ASSERT_TRUE(s.contains("recording_check")) << s.dump(1);
  EXPECT_TRUE(s["recording_check"].value("ok", false)) << s["recording_check"].dump();
  for (const char* t : {"uvms/state", "uvms/command", "uvms/estimate", "uvms/reference",
                        "uvms/truth", "uvms/gains"}) {
    EXPECT_EQ(num(s, t, "lost"), 0u) << t;
    EXPECT_EQ(num(s, t, "recorded"), num(s, t, "published")) << t;
  }
  EXPECT_GE(num(s, "uvms/state", "published"), 20000u);
  // The file itself, per writer: contiguous DDS sequence numbers from 1. Cyclone DDS does not
  // expose them (recorded as 0): there the payloads' own seq must increase instead.
  uvms::bag::BagReader bag(r.dir / "run.db");
  EXPECT_EQ(bag.meta("closed").value_or(""), "true");
  EXPECT_EQ(bag.meta("vendor").value_or(""), ut::test_vendor_name());
  const bool dds_seq = ut::test_vendor() == ud::Vendor::kFastdds;
  ud::for_each_topic([&](const auto& spec) {
    using T = typename std::decay_t<decltype(spec)>::Type;
    const std::string t(spec.name);
    if (t == "uvms/gains" || t == "uvms/health") return;
    std::map<std::string, std::vector<std::uint64_t>> seqs;
    bag.for_each(bag.topic(t).id, [&](const uvms::bag::Row& row) {
      T sample;
      EXPECT_TRUE(ud::deserialize(row.payload.data(), row.payload.size(), sample)) << t;
      seqs[uvms::bag::writer_hex(row.writer)].push_back(dds_seq ? row.seq : sample.seq());
      return true;
    });
    ASSERT_EQ(seqs.size(), 1u) << t << ": one writer expected";
    const auto& v = seqs.begin()->second;
    ASSERT_FALSE(v.empty()) << t;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (dds_seq) {
        ASSERT_EQ(v[i], i + 1) << t << ": sequence " << i + 1 << " missing or out of order";
      } else if (i > 0) {
        // A payload seq may skip (a realtime controller's overrun): in order, and the count
        // below says none is missing.
        ASSERT_GT(v[i], v[i - 1]) << t << ": out of order at row " << i;
      }
    }
    EXPECT_EQ(v.size(), num(s, t, "published")) << t;
  });
  std::printf("[ figures  ] realtime 20 s: state %llu, rows %llu, payload %.1f MB, backlog_max %llu, "
              "recorder cpu_share %.3f\n",
              static_cast<unsigned long long>(num(s, "uvms/state", "recorded")),
              static_cast<unsigned long long>(s["recorder"].value("rows", 0ull)),
              s["recorder"].value("payload_bytes", 0.0) / 1e6,
              static_cast<unsigned long long>(s["recorder"].value("backlog_max", 0ull)),
              s["recorder"].value("cpu_share", 0.0));
}

// SIGKILL mid-run: the run goes on (the recorder is not required for the loop), the file
// opens, is marked not closed, and holds every state this test received more than
// recorder.flush_ms (+ 100 ms of scheduling margin) before the kill. In realtime, where the
// recorder keeps pace: lockstep without an optimiser runs 6-7 times faster than real time,
// 30,000-35,000 rows/s, more than the recorder writes on this machine, and its reader may then
// hold up to max_samples_per_instance (5000, 0.7 s at that pace) that a kill loses by design
// (measured on Cyclone DDS: 300 to 2500 of the required states missing).
TEST(Recording, ASigkilledRecorderLeavesAReadableFileUpToItsFlushBound) {
  const RunResult r = run("recording-sigkill",
                          {"duration_s=8", "clock=realtime", "processes.0.required=false",
                           "optimizer.instances=0"},
                          std::uint64_t{4000});
  ASSERT_TRUE(r.killed);
  EXPECT_EQ(r.compose_exit, 0) << ut::read_file(r.dir.parent_path() / "compose.log");
  uvms::bag::BagReader bag(r.dir / "run.db");
  EXPECT_EQ(bag.meta("closed").value_or(""), "false");
  std::set<std::uint64_t> recorded;  // plant seq of every recorded state
  bag.for_each(bag.topic("uvms/state").id, [&](const uvms::bag::Row& row) {
    uvms::State st;
    EXPECT_TRUE(ud::deserialize(row.payload.data(), row.payload.size(), st));
    recorded.insert(st.seq());
    return true;
  });
  const std::int64_t bound_ns = (100 + 100) * 1'000'000LL;  // flush_ms + margin
  std::uint64_t must = 0, missing = 0;
  for (const auto& [seq, t] : r.state_seen_ns) {
    if (t > r.kill_ns - bound_ns) continue;
    ++must;
    missing += recorded.count(seq) ? 0 : 1;
  }
  EXPECT_GT(must, 1000u);
  EXPECT_EQ(missing, 0u) << "of " << must << " states received before kill - bound";
  std::printf("[ figures  ] recorder killed: %zu states in the file, %llu required by the bound, "
              "%zu seen by the test\n",
              recorded.size(), static_cast<unsigned long long>(must), r.state_seen_ns.size());
}

namespace {

// Runs bin/uvms-bag ARGS..., returns (exit code, stdout+stderr).
std::pair<int, std::string> bag_tool(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv{(ut::bin_dir() / "uvms-bag").string()};
  argv.insert(argv.end(), args.begin(), args.end());
  ut::ChildProcess p(argv, log);
  const auto status = p.wait(120s);
  int code = -1;
  if (status && WIFEXITED(*status)) code = WEXITSTATUS(*status);
  return {code, ut::read_file(log)};
}

std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace

// Two lockstep runs with one seed record the same samples: uvms-bag diff says identical; the
// counts uvms-bag info reads from the file are the publishers' own.
TEST(Recording, TwoLockstepRunsAreIdenticalRecordingsAndInfoAgreesWithThePublishers) {
  const std::vector<std::string> sets{"duration_s=1.5", "optimizer.max_evals=3000"};
  const RunResult a = run("recording-lockstep-a", sets);
  const RunResult b = run("recording-lockstep-b", sets);
  ASSERT_EQ(a.compose_exit, 0);
  ASSERT_EQ(b.compose_exit, 0);
  const auto [diff_rc, diff_out] = bag_tool(
      {"diff", (a.dir / "run.db").string(), (b.dir / "run.db").string()}, a.dir / "diff.log");
  EXPECT_EQ(diff_rc, 0) << diff_out;
  EXPECT_NE(diff_out.find("identical"), std::string::npos) << diff_out;
  const auto [info_rc, info_out] =
      bag_tool({"info", (a.dir / "run.db").string(), "--json"}, a.dir / "info.json");
  ASSERT_EQ(info_rc, 0) << info_out;
  const nlohmann::json info = nlohmann::json::parse(info_out);
  const std::string text = info.dump();
  for (const char* t : {"uvms/state", "uvms/command", "uvms/estimate", "uvms/reference",
                        "uvms/truth", "uvms/gains"}) {
    const std::uint64_t published = num(a.summary, t, "published");
    // The topic's sample count as uvms-bag info reports it.
    std::uint64_t samples = ~0ull;
    for (const auto& topic : info.at("topics")) {
      if (topic.value("name", "") == t) samples = topic.value("samples", ~0ull);
    }
    EXPECT_EQ(samples, published) << t << " in " << text.substr(0, 400);
  }
}

// The plots: uvms-bag plot writes every figure with the data it drew beside it; the
// end-effector error data equals ee_pose - ee_d decoded from run.db.
TEST(Recording, PlotsAreWrittenWithTheirDataAndTheDataMatchesTheRecording) {
  const RunResult r = run("recording-plots", {"duration_s=2", "optimizer.max_evals=2000"});
  ASSERT_EQ(r.compose_exit, 0);
  const fs::path out = r.dir / "plots-test";
  const auto [rc, log] = bag_tool({"plot", (r.dir / "run.db").string(), "--out", out.string()},
                                  r.dir / "plot.log");
  ASSERT_EQ(rc, 0) << log;
  for (const char* f : {"ee_error", "ee_path_3d", "vehicle_velocity", "joint_velocity",
                        "vehicle_acceleration", "joint_acceleration", "vehicle_forces",
                        "joint_torques", "disturbance_estimate", "gains"}) {
    EXPECT_TRUE(fs::exists(out / (std::string(f) + ".png"))) << f;
    EXPECT_TRUE(fs::exists(out / (std::string(f) + ".csv"))) << f;
  }
  // ee_error.csv: state_seq, t_s, err_x_mm, err_y_mm, err_z_mm, ...
  std::map<std::uint64_t, std::array<double, 3>> ee, ee_d;
  uvms::bag::BagReader bag(r.dir / "run.db");
  bag.for_each(bag.topic("uvms/state").id, [&](const uvms::bag::Row& row) {
    uvms::State st;
    if (ud::deserialize(row.payload.data(), row.payload.size(), st)) {
      ee[st.seq()] = {st.ee_pose()[0], st.ee_pose()[1], st.ee_pose()[2]};
    }
    return true;
  });
  bag.for_each(bag.topic("uvms/reference").id, [&](const uvms::bag::Row& row) {
    uvms::Reference ref;
    if (ud::deserialize(row.payload.data(), row.payload.size(), ref)) {
      ee_d[ref.state_seq()] = {ref.ee_d()[0], ref.ee_d()[1], ref.ee_d()[2]};
    }
    return true;
  });
  std::ifstream f(out / "ee_error.csv");
  std::string line;
  std::getline(f, line);
  const auto header = csv_fields(line);
  ASSERT_GE(header.size(), 5u);
  ASSERT_EQ(header[0], "state_seq");
  const double scale = header[2].find("_mm") != std::string::npos ? 1e3 : 1.0;
  std::size_t checked = 0;
  while (std::getline(f, line)) {
    const auto v = csv_fields(line);
    const auto seq = static_cast<std::uint64_t>(std::stoull(v[0]));
    ASSERT_TRUE(ee.count(seq) && ee_d.count(seq)) << "seq " << seq;
    for (int i = 0; i < 3; ++i) {
      const double want = (ee[seq][static_cast<std::size_t>(i)] - ee_d[seq][static_cast<std::size_t>(i)]) * scale;
      EXPECT_NEAR(std::stod(v[static_cast<std::size_t>(2 + i)]), want, 1e-9 * (1 + std::abs(want)))
          << "seq " << seq << " axis " << i;
    }
    ++checked;
  }
  EXPECT_GT(checked, 1000u);
}

// Replay: uvms-bag play of a recording while a second uvms-recorder records gives the same
// samples (payloads and order per topic): uvms-bag diff of the two files says identical.
TEST(Recording, PlayingARecordingIntoASecondRecorderReproducesIt) {
  const RunResult a = run("recording-replay-source", {"duration_s=1", "optimizer.max_evals=2000"});
  ASSERT_EQ(a.compose_exit, 0);
  ut::DomainLease lease;
  const fs::path b = a.dir / "replayed.db";
  ut::ChildProcess recorder({(ut::bin_dir() / "uvms-recorder").string(), "--scenario",
                             (a.dir / "scenario.resolved.yaml").string(), "--domain",
                             std::to_string(lease.domain()), "--set", "recorder.file=" + b.string(),
                             "--metrics", (a.dir / "replay-recorder.json").string()},
                            a.dir / "replay-recorder.log");
  std::this_thread::sleep_for(1500ms);  // its readers exist; play waits for them to match too
  const auto [rc, log] = bag_tool({"play", (a.dir / "run.db").string(), "--rate", "0",
                                   "--domain", std::to_string(lease.domain())},
                                  a.dir / "play.log");
  ASSERT_EQ(rc, 0) << log;
  recorder.signal(SIGINT);
  const auto status = recorder.wait(30s);
  ASSERT_TRUE(status && WIFEXITED(*status) && WEXITSTATUS(*status) == 0)
      << ut::read_file(a.dir / "replay-recorder.log");
  const auto [diff_rc, diff_out] = bag_tool(
      {"diff", (a.dir / "run.db").string(), b.string(), "--topics",
       "uvms/state,uvms/command,uvms/estimate,uvms/reference,uvms/truth,uvms/gains"},
      a.dir / "replay-diff.log");
  EXPECT_EQ(diff_rc, 0) << diff_out;
  std::printf("[ figures  ] replay into a second recorder:\n%s", diff_out.c_str());
}

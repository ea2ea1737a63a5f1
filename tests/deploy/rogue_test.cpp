// Input safety against a hostile participant (DESIGN.md section 10.5): uvms-rogue, a separate
// DDS program, joins the run's domain and writes bad or foreign samples while the graph runs
// under uvms-compose. Each test checks what the nodes did with them: refused and counted per
// topic and reason (summary.json "rejected"), and the run's figures untouched.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "config/metrics.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace ut = uvms::testing;

namespace {

struct Rogue {
  std::vector<std::string> args;  // after the common ones
};

struct RunResult {
  int exit = -1;
  nlohmann::json summary;
  std::vector<std::string> rogue_out;
  fs::path dir;
};

std::uint64_t count(const nlohmann::json& rejected, const std::string& topic,
                    const std::string& reason) {
  if (!rejected.contains(topic) || !rejected[topic].contains(reason)) return 0;
  return rejected[topic][reason].get<std::uint64_t>();
}

// grasp.yaml with `sets`, and the rogues started beside it on the same domain.
RunResult run(const std::string& tag, const std::vector<std::string>& sets,
              const std::vector<Rogue>& rogues, std::optional<std::size_t> extra_readers = {}) {
  ut::DomainLease lease;
  RunResult r;
  r.dir = ut::fresh_dir(tag);
  const std::string run_id = tag + "-run";
  std::vector<std::string> argv{
      (ut::bin_dir() / "uvms-compose").string(),
      "up",
      (ut::source_dir() / "deploy/scenarios/grasp.yaml").string(),
      "--out",
      (r.dir / "run").string(),
      "--domain",
      std::to_string(lease.domain()),
      "--run-id",
      run_id,
      "--quiet",
      "--timeout",
      "120",
      "--set",
      "recorder.plots=false",
      "--set",
      "dds.vendor=" + ut::test_vendor_name(),
      "--set",
      "plant.extra_state_readers=" + std::to_string(extra_readers.value_or(rogues.size()))};
  for (const auto& s : sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  ut::ChildProcess compose(argv, r.dir / "compose.log");
  std::vector<std::unique_ptr<ut::ChildProcess>> children;
  for (std::size_t i = 0; i < rogues.size(); ++i) {
    std::vector<std::string> a{(ut::bin_dir() / "uvms-rogue").string(),
                               "--domain",
                               std::to_string(lease.domain()),
                               "--vendor",
                               ut::test_vendor_name(),
                               "--profiles",
                               ut::profiles_file().string(),
                               "--cyclone-config",
                               ut::cyclone_config_file().string(),
                               "--run",
                               run_id};
    a.insert(a.end(), rogues[i].args.begin(), rogues[i].args.end());
    children.push_back(
        std::make_unique<ut::ChildProcess>(a, r.dir / ("rogue-" + std::to_string(i) + ".log")));
  }
  const auto st = compose.wait(180s);
  r.exit = st && WIFEXITED(*st) ? WEXITSTATUS(*st) : -1;
  for (std::size_t i = 0; i < children.size(); ++i) {
    children[i]->wait(30s);
    r.rogue_out.push_back(ut::read_file(r.dir / ("rogue-" + std::to_string(i) + ".log")));
  }
  if (fs::exists(r.dir / "run/summary.json")) {
    r.summary = uvms::config::read_json_file(r.dir / "run/summary.json");
  }
  return r;
}

std::uint64_t rounds(const std::string& rogue_log) {
  const auto at = rogue_log.find("\"rounds\": ");
  return at == std::string::npos ? 0 : std::stoull(rogue_log.substr(at + 10));
}

}  // namespace

// 1. Lockstep, unsecured: one rogue claims every role of the run (USER_DATA, as anyone on the
// domain can) and writes NaN, Inf, out-of-range and out-of-sequence samples on every topic;
// another, without an identity, writes well-formed commands, estimates and states. Every such
// sample is refused and counted, and the run is bit-identical to the run without rogues.
TEST(Rogue, BadSamplesOnEveryTopicAreRefusedAndTheLockstepRunIsBitIdentical) {
  const std::vector<std::string> sets{"duration_s=4"};
  const RunResult base = run("rogue-base", sets, {});
  ASSERT_EQ(base.exit, 0) << ut::read_file(base.dir / "compose.log");
  const RunResult r = run(
      "rogue-bad", sets,
      {{{"--impersonate", "--kind",  "mix",     "--from-step", "200",     "--for-steps", "3000",
         "--topic",       "state",   "--topic", "command",     "--topic", "estimate",    "--topic",
         "reference",     "--topic", "gains",   "--topic",     "truth",   "--topic",     "health"}},
       {{"--kind", "valid", "--from-step", "200", "--for-steps", "3000", "--topic", "command",
         "--topic", "estimate", "--topic", "state"}}});
  ASSERT_EQ(r.exit, 0) << ut::read_file(r.dir / "compose.log");
  ASSERT_GT(rounds(r.rogue_out[0]), 20u) << r.rogue_out[0];
  ASSERT_GT(rounds(r.rogue_out[1]), 20u) << r.rogue_out[1];
  const auto& rej = r.summary["rejected"];
  for (const char* t : {"uvms/state", "uvms/command", "uvms/estimate", "uvms/reference"}) {
    EXPECT_GT(count(rej, t, "non_finite"), 0u) << t << ": " << rej.dump();
    EXPECT_GT(count(rej, t, "out_of_range"), 0u) << t << ": " << rej.dump();
    EXPECT_GT(count(rej, t, "sequence"), 0u) << t << ": " << rej.dump();
  }
  EXPECT_GT(count(rej, "uvms/gains", "non_finite"), 0u) << rej.dump();
  EXPECT_GT(count(rej, "uvms/gains", "out_of_range"), 0u) << rej.dump();
  for (const char* t : {"uvms/state", "uvms/command", "uvms/estimate"}) {
    EXPECT_GT(count(rej, t, "foreign_writer"), 0u) << t << ": " << rej.dump();
  }
  EXPECT_EQ(base.summary["rejected"]["total"], 0) << base.summary["rejected"].dump();
  // Nothing refused reached the control loop: the lockstep figures are the same to the bit.
  EXPECT_TRUE(r.summary["deterministic"].get<bool>());
  for (const char* k : {"ee_error_rms_m", "ee_error_max_m", "ee_error_final_m", "gains_updates",
                        "saturated_steps"}) {
    EXPECT_EQ(r.summary[k], base.summary[k]) << k;
  }
  // Not estimate_error_rms: the plant computes it from a keep-last reader of uvms/estimate, where
  // a flood of samples of the same instance (vehicle 0) may displace real ones before the gate
  // sees them. The control path reads KEEP_ALL, so nothing is displaced there (the figures above).
  for (std::size_t i = 0; i < 12; ++i) {
    const double b = base.summary["estimate_error_rms"][i].get<double>();
    EXPECT_NEAR(r.summary["estimate_error_rms"][i].get<double>(), b, 0.01 * b + 1e-12) << i;
  }
  // ... and nothing refused reached the recording: every writer's count is what was recorded.
  EXPECT_TRUE(r.summary["recording_check"]["ok"].get<bool>()) << r.summary["recording_check"];
}

// 2. Realtime, unsecured, the two probes at once for 2 s: NaN estimates from a rogue
// claiming the observer's role, and well-formed commands at the eq. 39 limits whose seq and
// state_seq run ahead of the run, from a writer of no identity. The commands are foreign (never
// applied, never stale), the estimates refused; the arm holds as without the rogues.
// The rogues run on SCHED_FIFO 1, below the loops: on sched other, a saturated machine woke them
// 50-250 times in the 2 s, too few rounds for the attack. They write at 250 Hz each: at 500 Hz,
// once they got the CPU, the graph's Fast DDS observer and controller overran 2,000 periods on
// this 2-core machine and the arm left by 7 mm, a test of the machine, not of the refusal.
TEST(Rogue, ForeignCommandsAndNanEstimatesInRealtimeLeaveNoStaleStreamAndTheArmHolds) {
  const std::vector<std::string> sets{"clock=realtime", "duration_s=8"};
  const RunResult base = run("rogue-rt-base", sets, {});
  ASSERT_EQ(base.exit, 0) << ut::read_file(base.dir / "compose.log");
  const RunResult r = run("rogue-rt", sets,
                          {{{"--impersonate", "--kind", "nan", "--from-step", "3000", "--for-s",
                             "2", "--every", "4", "--topic", "estimate", "--sched-fifo", "1"}},
                           {{"--kind", "valid", "--from-step", "3000", "--for-s", "2", "--every",
                             "4", "--topic", "command", "--sched-fifo", "1"}}});
  ASSERT_EQ(r.exit, 0) << ut::read_file(r.dir / "compose.log");
  ASSERT_GT(rounds(r.rogue_out[0]), 300u) << r.rogue_out[0];
  ASSERT_GT(rounds(r.rogue_out[1]), 300u) << r.rogue_out[1];
  const auto& rej = r.summary["rejected"];
  EXPECT_GE(count(rej, "uvms/command", "foreign_writer"), rounds(r.rogue_out[1]) * 9 / 10)
      << rej.dump();
  EXPECT_GE(count(rej, "uvms/estimate", "non_finite"), rounds(r.rogue_out[0]) * 9 / 10)
      << rej.dump();
  const auto& plant = r.summary["nodes"]["plant"]["plant"];
  EXPECT_EQ(plant["stale_commands"], 0) << plant.dump();
  EXPECT_EQ(r.summary["nodes"]["controller"]["controller"]["invalid_steps"], 0);
  const double base_max = base.summary["ee_error_max_m"].get<double>();
  EXPECT_LE(r.summary["ee_error_max_m"].get<double>(), 2.0 * base_max)
      << "without the rogues: " << base_max;
  // No recording check here: on this 2-core machine, under deploy/test, the recorder (which
  // receives the rogues' samples too, to refuse them) fell behind on Fast DDS and lost rows in
  // one run of two. The lockstep test above checks the recording under attack.
}

namespace {

// A security folder for grasp.yaml's graph, plus "intruder": a valid identity that may read
// uvms/state and uvms/gains and write nothing.
fs::path security_dir(const fs::path& dir) {
  const fs::path sec = dir / "security";
  ut::ChildProcess init(
      {(ut::bin_dir() / "uvms-compose").string(), "security", "init", sec.string(), "--scenario",
       (ut::source_dir() / "deploy/scenarios/grasp.yaml").string(), "--identity",
       "intruder::uvms/state,uvms/gains"},
      dir / "security-init.log");
  const auto st = init.wait(120s);
  EXPECT_TRUE(st && WIFEXITED(*st) && WEXITSTATUS(*st) == 0)
      << ut::read_file(dir / "security-init.log");
  return sec;
}

}  // namespace

// 3. DDS Security on (dds.security: on): a rogue without certificates sees nothing and is
// heard by no one, and a rogue with a valid identity but no write permission on uvms/command
// cannot create the writer. The secured lockstep run is bit-identical to the run without
// them, and to the unsecured run: security changes who may speak, not what is computed.
TEST(Rogue, OnASecuredDomainNeitherAnUnknownNorAnUnpermittedParticipantMovesThePlant) {
  const auto dir = ut::fresh_dir("rogue-sec");
  const fs::path sec = security_dir(dir);
  ASSERT_TRUE(fs::exists(sec / "intruder.permissions.p7s"));
  const std::vector<std::string> plain{"duration_s=3"};
  const std::vector<std::string> secured{"duration_s=3", "dds.security=on",
                                         "dds.security_dir=" + sec.string()};
  const RunResult unsecured = run("rogue-sec-plain", plain, {});
  ASSERT_EQ(unsecured.exit, 0) << ut::read_file(unsecured.dir / "compose.log");
  const RunResult base = run("rogue-sec-base", secured, {});
  ASSERT_EQ(base.exit, 0) << ut::read_file(base.dir / "compose.log");
  const RunResult r =
      run("rogue-sec", secured,
          {// No certificates: blind, claiming the controller's and the observer's roles.
           {{"--impersonate", "--blind", "--kind", "valid", "--for-s", "6", "--topic", "command",
             "--topic", "estimate", "--topic", "state"}},
           // A valid identity without permission to write uvms/command or uvms/state.
           {{"--security-dir", sec.string(), "--identity", "intruder", "--kind", "valid",
             "--from-step", "100", "--for-steps", "2000", "--timeout-s", "5", "--topic", "command",
             "--topic", "state"}}},
          1);  // the plant waits for the intruder's state reader: it may read
  ASSERT_EQ(r.exit, 0) << ut::read_file(r.dir / "compose.log");
  EXPECT_GT(rounds(r.rogue_out[0]), 1000u) << r.rogue_out[0];
  // Both writers refused by the permissions, at creation.
  EXPECT_NE(r.rogue_out[1].find("\"refused\": 2"), std::string::npos) << r.rogue_out[1];
  // Nothing of theirs reached a node: not even refused at the edge.
  EXPECT_EQ(r.summary["rejected"]["total"], 0) << r.summary["rejected"].dump();
  EXPECT_TRUE(r.summary["deterministic"].get<bool>());
  for (const char* k : {"ee_error_rms_m", "ee_error_max_m", "ee_error_final_m", "gains_updates",
                        "estimate_error_rms"}) {
    EXPECT_EQ(r.summary[k], base.summary[k]) << k;
    EXPECT_EQ(base.summary[k], unsecured.summary[k]) << k << " (security on against off)";
  }
  EXPECT_TRUE(r.summary["recording_check"]["ok"].get<bool>()) << r.summary["recording_check"];
}

// 4. A missing or incomplete security folder is one line naming the file, exit 2, before any
// process starts; so is security with a mixed-vendor graph.
TEST(Rogue, SecurityConfigurationErrorsAreOneLineAndExit2) {
  const auto dir = ut::fresh_dir("rogue-sec-bad");
  fs::create_directories(dir / "empty");
  struct Case {
    std::vector<std::string> sets;
    std::string expect;
  };
  const std::vector<Case> cases{
      {{"dds.security=on"}, "needs dds.security_dir"},
      {{"dds.security=on", "dds.security_dir=" + (dir / "nowhere").string()}, "is not a directory"},
      {{"dds.security=on", "dds.security_dir=" + (dir / "empty").string()},
       (dir / "empty" / "ca.pem").string() + " is missing"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> argv{(ut::bin_dir() / "uvms-compose").string(), "validate",
                                  (ut::source_dir() / "deploy/scenarios/grasp.yaml").string()};
    for (const auto& s : c.sets) {
      argv.push_back("--set");
      argv.push_back(s);
    }
    const fs::path log_file = dir / ("validate-" + std::to_string(&c - cases.data()) + ".log");
    ut::ChildProcess v(argv, log_file);
    const auto st = v.wait(30s);
    ASSERT_TRUE(st && WIFEXITED(*st));
    EXPECT_EQ(WEXITSTATUS(*st), 2) << c.expect;
    const std::string log = ut::read_file(log_file);
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
    EXPECT_NE(log.find(c.expect), std::string::npos) << log;
  }
  // A mixed-vendor graph with security on.
  const fs::path sec = security_dir(dir);
  ut::ChildProcess v({(ut::bin_dir() / "uvms-compose").string(), "validate",
                      (ut::source_dir() / "deploy/scenarios/grasp-mixed.yaml").string(), "--set",
                      "dds.security=on", "--set", "dds.security_dir=" + sec.string()},
                     dir / "mixed.log");
  const auto st = v.wait(30s);
  ASSERT_TRUE(st && WIFEXITED(*st));
  EXPECT_EQ(WEXITSTATUS(*st), 2);
  const std::string log = ut::read_file(dir / "mixed.log");
  EXPECT_NE(log.find("needs one DDS vendor"), std::string::npos) << log;
}

// uvms-compose and uvms-topic as a user runs them: real processes on a private domain.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>
#include <utility>
#include <vector>

#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace ut = uvms::testing;

namespace {

std::string node() { return (ut::bin_dir() / "uvms-test-node").string(); }
std::string compose() { return (ut::bin_dir() / "uvms-compose").string(); }

// A scenario with the given processes block, on the lease's domain.
fs::path write_scenario(const fs::path& dir, int domain, const std::string& processes) {
  const fs::path file = dir / "scenario.yaml";
  std::ofstream(file) << "name: compose-test\n"
                      << "duration_s: 5\n"
                      << "dds:\n  domain: " << domain << "\n  profiles_file: "
                      << ut::profiles_file().string() << "\n"
                      << "processes:\n"
                      << processes;
  return file;
}

std::string process(const std::string& name, const std::string& args,
                    const std::string& extra = "") {
  return "  - name: " + name + "\n    command: " + node() + "\n    args: [" + args + "]\n" + extra;
}

nlohmann::json summary(const fs::path& out) {
  return nlohmann::json::parse(ut::read_file(out / "summary.json"));
}

// Waits until every named node has written its "running" line... i.e. until compose has
// started all of them: the children's command lines carry the run folder.
bool wait_children(const fs::path& out, std::size_t n, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (ut::processes_matching((out / "scenario.resolved.yaml").string()).size() >= n &&
        ut::read_file(out / "compose.log").find("started b") != std::string::npos) {
      return true;
    }
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

void expect_no_child_left(const fs::path& out) {
  EXPECT_TRUE(ut::processes_matching((out / "scenario.resolved.yaml").string()).empty());
}

int exit_code(const std::optional<int>& status) {
  return status && WIFEXITED(*status) ? WEXITSTATUS(*status) : -1;
}

void stop_by_signal(int sig, int expected_code) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("compose-signal");
  const auto out = dir / "run";
  const auto file = write_scenario(dir, lease.domain(),
                                   process("a", "--publish-state, '50'") + process("b", ""));
  fs::create_directories(out);
  ut::ChildProcess c({compose(), "up", file.string(), "--out", out.string()}, out / "compose.log");
  ASSERT_TRUE(wait_children(out, 2, 30s)) << ut::read_file(out / "compose.log");
  c.signal(sig);
  const auto status = c.wait(20s);
  ASSERT_TRUE(status.has_value()) << "uvms-compose did not exit";
  EXPECT_EQ(exit_code(status), expected_code) << ut::read_file(out / "compose.log");
  expect_no_child_left(out);
  const auto j = summary(out);
  EXPECT_EQ(j["outcome"], sig == SIGINT ? "sigint" : "sigterm");
  // Both nodes stopped cleanly on SIGINT and wrote their metrics.
  EXPECT_EQ(j["processes"]["a"]["exit_code"], 0);
  EXPECT_EQ(j["nodes"]["a"]["stopped_by_signal"], true);
  EXPECT_GT(j["nodes"]["a"]["summary"]["test_samples_published"].get<int>(), 0);
}

}  // namespace

TEST(Compose, SigintStopsEveryChild) { stop_by_signal(SIGINT, 130); }

TEST(Compose, SigtermStopsEveryChild) { stop_by_signal(SIGTERM, 143); }

TEST(Compose, RequiredChildFailureStopsTheRunAndFails) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("compose-fail");
  const auto out = dir / "run";
  fs::create_directories(out);
  const auto file = write_scenario(
      dir, lease.domain(), process("a", "") + process("b", "--exit-after, '1', --exit-code, '3'"));
  ut::ChildProcess c({compose(), "up", file.string(), "--out", out.string()}, out / "compose.log");
  const auto status = c.wait(30s);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(exit_code(status), 1) << ut::read_file(out / "compose.log");
  expect_no_child_left(out);
  const auto j = summary(out);
  EXPECT_EQ(j["outcome"], "failed");
  EXPECT_EQ(j["processes"]["b"]["exit_code"], 3);
  EXPECT_EQ(j["processes"]["a"]["exit_code"], 0);  // stopped by compose, cleanly
}

// The node shell's teardown bound (node/node.hpp, results_ready): a node whose DDS teardown
// never ends (Fast DDS 2.9 after a peer was SIGKILLed) still leaves its metrics and exits with
// its run's code; a node whose teardown ends exits at once and says nothing about it.
TEST(NodeShell, ABlockedTeardownStillWritesTheMetricsAndExitsWithTheRunsCode) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("node-teardown");
  const auto file = write_scenario(dir, lease.domain(), process("a", ""));
  for (const bool hang : {true, false}) {
    const fs::path metrics = dir / (hang ? "hang.json" : "clean.json");
    const fs::path log = dir / (hang ? "hang.log" : "clean.log");
    std::vector<std::string> argv{node(),       "--scenario", file.string(), "--metrics",
                                  metrics.string(), "--exit-after", "0.3", "--exit-code", "3"};
    if (hang) argv.push_back("--hang-after-results");
    ut::ChildProcess n(argv, log);
    const auto status = n.wait(30s);
    ASSERT_TRUE(status.has_value()) << "the node did not exit; hang " << hang;
    EXPECT_EQ(exit_code(status), 3) << ut::read_file(log);
    const auto m = nlohmann::json::parse(ut::read_file(metrics));
    EXPECT_EQ(m.value("exit_code", -1), 3);
    EXPECT_TRUE(m["summary"].contains("test_samples_published"));
    EXPECT_EQ(ut::read_file(log).find("DDS teardown did not finish") != std::string::npos, hang)
        << ut::read_file(log);
  }
}

TEST(Compose, ChildThatIgnoresSigintIsKilledAfterItsGracePeriod) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("compose-kill");
  const auto out = dir / "run";
  fs::create_directories(out);
  const auto file = write_scenario(
      dir, lease.domain(),
      process("a", "--ignore-stop", "    stop_grace_s: 0.5\n") + process("b", ""));
  ut::ChildProcess c({compose(), "up", file.string(), "--out", out.string()}, out / "compose.log");
  ASSERT_TRUE(wait_children(out, 2, 30s)) << ut::read_file(out / "compose.log");
  c.signal(SIGINT);
  ASSERT_TRUE(c.wait(20s).has_value());
  expect_no_child_left(out);
  const auto j = summary(out);
  EXPECT_EQ(j["processes"]["a"]["signal"], SIGKILL);
  EXPECT_NE(ut::read_file(out / "compose.log").find("a did not stop within"), std::string::npos);
}

TEST(Compose, RestartPolicyRestartsACrashedChildAndCountsIt) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("compose-restart");
  const auto out = dir / "run";
  fs::create_directories(out);
  const auto marker = dir / "crashed-once";
  const auto file = write_scenario(
      dir, lease.domain(),
      process("a", "--exit-after, '4'", "    ends_run: true\n") +
          process("b", "--crash-after, '0.3', --crash-once, '" + marker.string() + "'",
                  "    restart: on-failure\n    max_restarts: 2\n"));
  ut::ChildProcess c({compose(), "up", file.string(), "--out", out.string()}, out / "compose.log");
  const auto status = c.wait(40s);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(exit_code(status), 0) << ut::read_file(out / "compose.log");
  EXPECT_TRUE(fs::exists(marker));  // it did crash once
  const auto j = summary(out);
  EXPECT_EQ(j["outcome"], "completed");
  EXPECT_EQ(j["processes"]["b"]["restarts"], 1);
  EXPECT_EQ(j["processes"]["b"]["exit_code"], 0);
  EXPECT_EQ(j["deterministic"], false);  // a restart breaks lockstep determinism
  expect_no_child_left(out);
}

TEST(Compose, RestartPolicyGivesUpAfterMaxRestarts) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("compose-giveup");
  const auto out = dir / "run";
  fs::create_directories(out);
  const auto file = write_scenario(
      dir, lease.domain(),
      process("a", "") + process("b", "--crash-after, '0.2'",
                                 "    restart: on-failure\n    max_restarts: 2\n"));
  ut::ChildProcess c({compose(), "up", file.string(), "--out", out.string()}, out / "compose.log");
  const auto status = c.wait(60s);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(exit_code(status), 1);
  const auto j = summary(out);
  EXPECT_EQ(j["processes"]["b"]["restarts"], 2);
  EXPECT_EQ(j["processes"]["b"]["signal"], SIGABRT);
  expect_no_child_left(out);
}

TEST(Compose, WritesTheResolvedScenarioEveryChildRuns) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("compose-resolved");
  const auto out = dir / "run";
  fs::create_directories(out);
  const auto file = write_scenario(dir, lease.domain(),
                                   process("a", "--exit-after, '0.5'", "    ends_run: true\n"));
  ut::ChildProcess c({compose(), "up", file.string(), "--out", out.string(), "--set",
                      "seed=77", "--set", "duration_s=2.5"},
                     out / "compose.log");
  ASSERT_EQ(exit_code(c.wait(30s)), 0) << ut::read_file(out / "compose.log");
  const std::string resolved = ut::read_file(out / "scenario.resolved.yaml");
  EXPECT_NE(resolved.find("seed: 77"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("duration_s: 2.5"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("domain: " + std::to_string(lease.domain())), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "logs" / "a.log"));
  const auto j = summary(out);
  EXPECT_EQ(j["seed"], 77);
  EXPECT_EQ(j["nodes"]["a"]["node"], "a");
}

TEST(Compose, UnknownOverrideKeyIsAOneLineErrorAndStartsNothing) {
  const auto dir = ut::fresh_dir("compose-badset");
  const auto file = write_scenario(dir, 150, process("a", ""));
  ut::ChildProcess c({compose(), "up", file.string(), "--out", (dir / "run").string(), "--set",
                      "dds.domian=3"},
                     dir / "compose.log");
  EXPECT_EQ(exit_code(c.wait(20s)), 2);
  const std::string log = ut::read_file(dir / "compose.log");
  EXPECT_EQ(log, "uvms-compose: --set dds.domian=3: dds.domian: unknown key (did you mean "
                 "'domain'?)\n");
  EXPECT_FALSE(fs::exists(dir / "run" / "summary.json"));
}

TEST(Compose, ValidateReportsAMissingExecutable) {
  const auto dir = ut::fresh_dir("compose-validate");
  const fs::path file = dir / "s.yaml";
  std::ofstream(file) << "processes:\n  - name: plant\n    command: uvms-no-such-node\n";
  ut::ChildProcess c({compose(), "validate", file.string()}, dir / "out.log");
  EXPECT_EQ(exit_code(c.wait(20s)), 2);
  EXPECT_NE(ut::read_file(dir / "out.log")
                .find("processes[0].command: 'uvms-no-such-node' not found"),
            std::string::npos)
      << ut::read_file(dir / "out.log");
}

// Each cross-field rule (issue 14) is caught by `uvms-compose validate` before anything starts:
// exit 2 and the file:line of the key.
TEST(Compose, ValidateRejectsEachCrossFieldErrorWithFileLineAndExit2) {
  const auto dir = ut::fresh_dir("compose-validate-rules");
  const std::vector<std::pair<std::string, std::string>> cases{
      {"controller:\n  rate_hz: 500\n", "s.yaml:2: controller.rate_hz: 500 Hz does not match"},
      {"gains:\n  p_max: 200\n", "s.yaml:2: gains.p: gains.p[0] = 225 is outside"},
      {"optimizer:\n  instances: 1\ngains:\n  delay_steps: 0\n",
       "s.yaml:4: gains.delay_steps: must be >= 1"},
      {"optimizer:\n  instances: 2\n  instance: 2\n",
       "s.yaml:3: optimizer.instance: optimizer.instance = 2 must be below"}};
  for (const auto& [yaml, expected] : cases) {
    const fs::path file = dir / "s.yaml";
    std::ofstream(file) << yaml;
    ut::ChildProcess c({compose(), "validate", file.string()}, dir / "out.log");
    EXPECT_EQ(exit_code(c.wait(20s)), 2) << yaml;
    EXPECT_NE(ut::read_file(dir / "out.log").find(expected), std::string::npos)
        << ut::read_file(dir / "out.log");
  }
}

TEST(Compose, ValidateAcceptsTheShippedScenario) {
  const auto dir = ut::fresh_dir("compose-grasp");
  for (const char* name : {"grasp.yaml", "grasp-sensors.yaml"}) {
    ut::ChildProcess c(
        {compose(), "validate", (ut::source_dir() / "deploy/scenarios" / name).string()},
        dir / "out.log");
    EXPECT_EQ(exit_code(c.wait(20s)), 0) << name << ": " << ut::read_file(dir / "out.log");
  }
}

TEST(UvmsTopic, EchoPrintsThreeStateSamplesFromAnyPublisher) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("topic-echo");
  const auto file = write_scenario(dir, lease.domain(), "  []\n");
  ut::ChildProcess pub({node(), "--scenario", file.string(), "--publish-state", "200"},
                       dir / "node.log");
  ut::ChildProcess echo({(ut::bin_dir() / "uvms-topic").string(), "echo", "uvms/state",
                         "--count", "3", "--domain", std::to_string(lease.domain()),
                         "--profiles", ut::profiles_file().string()},
                        dir / "echo.log");
  ASSERT_EQ(exit_code(echo.wait(30s)), 0) << ut::read_file(dir / "echo.log");
  const std::string text = ut::read_file(dir / "echo.log");
  std::size_t samples = 0;
  for (auto p = text.find("---\n"); p != std::string::npos; p = text.find("---\n", p + 1)) {
    ++samples;
  }
  EXPECT_EQ(samples, 3u) << text;
  EXPECT_NE(text.find("seq: "), std::string::npos);
  EXPECT_NE(text.find("q: ["), std::string::npos);
}

TEST(UvmsTopic, HzReportsTheRateAndNoGaps) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("topic-hz");
  const auto file = write_scenario(dir, lease.domain(), "  []\n");
  ut::ChildProcess pub({node(), "--scenario", file.string(), "--publish-state", "200"},
                       dir / "node.log");
  ut::ChildProcess hz({(ut::bin_dir() / "uvms-topic").string(), "hz", "uvms/state", "--count",
                       "400", "--domain", std::to_string(lease.domain()), "--profiles",
                       ut::profiles_file().string()},
                      dir / "hz.log");
  ASSERT_EQ(exit_code(hz.wait(30s)), 0) << ut::read_file(dir / "hz.log");
  const std::string text = ut::read_file(dir / "hz.log");
  const auto total = text.find("total  rate ");
  ASSERT_NE(total, std::string::npos) << text;
  const double rate = std::stod(text.substr(total + 12));
  EXPECT_GT(rate, 150.0) << text;
  EXPECT_LT(rate, 250.0) << text;
  EXPECT_NE(text.find("seq gaps 0\n", total), std::string::npos) << text;
}

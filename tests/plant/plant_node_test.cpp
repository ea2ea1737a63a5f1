// uvms-plant as a process on a private DDS domain, driven by a stand-in controller in this
// test: lockstep determinism, the degraded mode, realtime pacing and bad configuration.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/identity.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace ud = uvms::dds;
namespace ut = uvms::testing;

namespace {

std::string plant_bin() { return (ut::bin_dir() / "uvms-plant").string(); }

fs::path write_scenario(
    const fs::path& dir, int domain,
    const std::string& params_file = (ut::source_dir() / "model/uvms_params.yaml").string()) {
  const fs::path file = dir / "scenario.yaml";
  std::ofstream(file) << "name: plant-test\n"
                      << "clock: lockstep\n"
                      << "seed: 7\n"
                      << "duration_s: 0.5\n"
                      << "model:\n  params_file: " << params_file << "\n"
                      << "dds:\n  domain: " << domain
                      << "\n  profiles_file: " << ut::profiles_file().string()
                      << "\n  liveness_timeout_s: 5\n  discovery_timeout_s: 15\n";
  return file;
}

int exit_code(const std::optional<int>& status) {
  return status && WIFEXITED(*status) ? WEXITSTATUS(*status) : -1;
}

// A seeded function of k in [-1, 1] per channel.
double hash_unit(std::uint64_t k, int i) {
  std::uint64_t z =
      k * 0x9e3779b97f4a7c15ULL + static_cast<std::uint64_t>(i) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53 * 2.0 - 1.0;
}

// The fixed command sequence: moderate wrench and joint torques, and every 97th command
// outside the limits on surge (the plant clamps and counts it).
void fill_command(std::uint64_t k, uvms::Command& c) {
  c.vehicle(0);
  c.seq(k);
  c.state_seq(k);
  c.t_ns(static_cast<std::int64_t>(k) * 1'000'000);
  for (int i = 0; i < 12; ++i) {
    const double scale = i < 3 ? 400.0 : (i < 6 ? 100.0 : 60.0);
    c.tau()[static_cast<std::size_t>(i)] = scale * hash_unit(k, i);
  }
  if (k % 97 == 5) c.tau()[0] = 2500.0;
}

struct PlantRun {
  std::vector<uvms::State> states;
  std::vector<uvms::Truth> truths;
  int exit_code = -1;
  nlohmann::json metrics;
  std::string log;
  bool saw_running = false;
  std::uint64_t commands_sent = 0;
};

// The stand-in peers of one run.
struct Peers {
  bool controller = true;        ///< answers state k with fill_command(k) while answer(k)
  bool observer = false;         ///< publishes estimate k = kEstimate on every state k
  int sigint_after_states = -1;  ///< SIGINT to the plant after this many states (-1: never)
  /// Command k is flagged kCommandInvalid (the law had a non-finite input) while invalid(k).
  std::function<bool(std::uint64_t)> invalid = [](std::uint64_t) { return false; };
};

constexpr double kEstimate = 3.0;

// Starts uvms-plant with the peers, collects every state and truth until the plant exits.
PlantRun run_plant(const fs::path& dir, int domain, const fs::path& scenario,
                   const std::vector<std::string>& sets,
                   const std::function<bool(std::uint64_t)>& answer, const Peers& peers = {}) {
  PlantRun r;
  // This test plays the controller and the observer: one participant per role, as the plant
  // takes uvms/command from a controller's and uvms/estimate from an observer's (node/intake.hpp).
  auto options = ut::participant_options(domain, "plant_test");
  options.user_data = ud::to_user_data({"", "controller"});
  ud::Participant p(options);
  options.user_data = ud::to_user_data({"", "observer"});
  ud::Participant observer_p(options);
  ud::Reader<uvms::State> states(p, ud::topics::kState, ud::topics::kState.reader_all_profile);
  ud::Reader<uvms::Truth> truths(p, ud::topics::kTruth, ud::topics::kTruth.reader_all_profile);
  ud::Reader<uvms::Health> health(p, ud::topics::kHealth, ud::topics::kHealth.reader_all_profile);
  std::optional<ud::Writer<uvms::Command>> commands;
  std::optional<ud::Writer<uvms::Estimate>> estimates;
  // Offers a DEADLINE of 2 ms (node::stream_deadline with realtime.deadline_periods 2, as the
  // controller would): a realtime plant's command reader may request up to that.
  if (peers.controller) {
    commands.emplace(p, ud::topics::kCommand, std::string_view{},
                     ud::EndpointOptions{.deadline = 2ms});
  }
  if (peers.observer) estimates.emplace(observer_p, ud::topics::kEstimate);
  std::vector<std::string> argv{plant_bin(), "--scenario", scenario.string(), "--metrics",
                                (dir / "metrics.json").string()};
  for (const auto& s : sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  ut::ChildProcess child(argv, dir / "plant.log");
  if (commands) {
    EXPECT_EQ(commands->wait_for_readers(1, 20s), ud::WaitResult::kReady);
  }
  if (estimates) {
    EXPECT_EQ(estimates->wait_for_readers(1, 20s), ud::WaitResult::kReady);
  }
  uvms::Command c{};
  uvms::Estimate e{};
  uvms::State s{};
  uvms::Truth t{};
  uvms::Health h{};
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  bool exited = false, signalled = false;
  while (std::chrono::steady_clock::now() < deadline) {
    while (states.take_next(s)) {
      r.states.push_back(s);
      const std::uint64_t k = s.state_seq();
      if (estimates) {  // before the command, as an observer running in parallel would
        e.vehicle(0);
        e.seq(k);
        e.state_seq(k);
        e.t_ns(s.t_ns());
        e.tau_c().fill(kEstimate);
        estimates->write(e);
      }
      if (commands && answer(k)) {
        fill_command(k, c);
        c.flags(peers.invalid(k) ? uvms::kCommandInvalid : 0u);
        commands->write(c);
        ++r.commands_sent;
      }
    }
    while (truths.take_next(t)) r.truths.push_back(t);
    while (health.take_next(h)) {
      if (std::string(h.node().c_str()) == "plant" && h.node_state() == uvms::NODE_RUNNING) {
        r.saw_running = true;
      }
    }
    if (!signalled && peers.sigint_after_states >= 0 &&
        r.states.size() >= static_cast<std::size_t>(peers.sigint_after_states)) {
      child.signal(SIGINT);
      signalled = true;
    }
    if (exited) break;  // one more drain after the exit
    if (!child.running()) {
      exited = true;
      std::this_thread::sleep_for(100ms);
      continue;
    }
    states.wait(20ms);
  }
  r.exit_code = exit_code(child.wait(20s));
  r.log = ut::read_file(dir / "plant.log");
  const std::string m = ut::read_file(dir / "metrics.json");
  if (!m.empty()) r.metrics = nlohmann::json::parse(m);
  return r;
}

bool always(std::uint64_t) { return true; }

template <class A>
bool same_bits(const A& a, const A& b) {
  return std::memcmp(a.data(), b.data(), sizeof(a)) == 0;
}

}  // namespace

TEST(PlantNode, TwoLockstepRunsAreBitIdentical) {
  ut::DomainLease lease;
  std::vector<PlantRun> runs;
  for (int i = 0; i < 2; ++i) {
    const auto dir = ut::fresh_dir("plant-determinism");
    runs.push_back(run_plant(dir, lease.domain(), write_scenario(dir, lease.domain()), {}, always));
    const PlantRun& r = runs.back();
    ASSERT_EQ(r.exit_code, 0) << r.log;
    ASSERT_EQ(r.states.size(), 501u) << r.log;  // states 0..500, t = 0 .. 0.5 s
    EXPECT_TRUE(r.saw_running);
    const auto& sm = r.metrics["summary"];
    EXPECT_EQ(sm["steps"], 500);
    EXPECT_EQ(sm["deterministic"], true);
    EXPECT_EQ(sm["degraded_steps"], 0);
    EXPECT_EQ(sm["tau_limit_violations"], 6);  // k = 5, 102, 199, 296, 393, 490
    EXPECT_EQ(sm["rejected_commands"], 0);
    EXPECT_EQ(sm["tau_max_abs"][0], 2000.0);
    EXPECT_DOUBLE_EQ(sm["sim_duration_s"].get<double>(), 0.5);
    EXPECT_GT(sm["loop_latency_us"]["p50"].get<double>(), 0.0);
    EXPECT_GE(sm["loop_latency_us"]["max"].get<double>(),
              sm["loop_latency_us"]["p99"].get<double>());
    for (std::size_t k = 0; k < r.states.size(); ++k) {
      const uvms::State& s = r.states[k];
      ASSERT_EQ(s.seq(), k);
      ASSERT_EQ(s.t_ns(), static_cast<std::int64_t>(k) * 1'000'000);
      EXPECT_EQ(s.flags(), 0u);
      if (k == 0) continue;
      // tau_applied of state k is command k-1 after saturation.
      uvms::Command c;
      fill_command(k - 1, c);
      c.tau()[0] = std::min(c.tau()[0], 2000.0);
      ASSERT_TRUE(same_bits(s.tau_applied(), c.tau())) << "state " << k;
    }
  }
  ASSERT_EQ(runs[0].states.size(), runs[1].states.size());
  for (std::size_t k = 0; k < runs[0].states.size(); ++k) {
    const uvms::State& a = runs[0].states[k];
    const uvms::State& b = runs[1].states[k];
    ASSERT_TRUE(same_bits(a.q(), b.q())) << "q differs at state " << k;
    ASSERT_TRUE(same_bits(a.dq(), b.dq())) << "dq differs at state " << k;
    ASSERT_TRUE(same_bits(a.ddq(), b.ddq())) << "ddq differs at state " << k;
    ASSERT_TRUE(same_bits(a.nu(), b.nu())) << "nu differs at state " << k;
    ASSERT_TRUE(same_bits(a.quat(), b.quat())) << "quat differs at state " << k;
    ASSERT_TRUE(same_bits(a.ee_pose(), b.ee_pose())) << "ee_pose differs at state " << k;
    const double ea = a.energy(), eb = b.energy();
    ASSERT_EQ(std::memcmp(&ea, &eb, sizeof(double)), 0) << "energy differs at state " << k;
  }
  // The vehicle moved (the comparison is not between two resting states).
  EXPECT_GT(std::abs(runs[0].states.back().q()[0] - runs[0].states.front().q()[0]), 1e-4);
}

TEST(PlantNode, LockstepGoesDegradedWhenCommandsStopAndCarriesOn) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("plant-degraded");
  const PlantRun r = run_plant(dir, lease.domain(), write_scenario(dir, lease.domain()),
                               {"duration_s=0.05", "dds.liveness_timeout_s=0.3"},
                               [](std::uint64_t k) { return k < 10; });
  ASSERT_EQ(r.exit_code, 0) << r.log;
  ASSERT_EQ(r.states.size(), 51u);
  for (std::size_t k = 1; k < r.states.size(); ++k) {
    const std::uint32_t want = k <= 10 ? 0u : uvms::kStateSafeCommand | uvms::kStateCommandStale;
    EXPECT_EQ(r.states[k].flags(), want) << "state " << k;
  }
  const auto& sm = r.metrics["summary"];
  EXPECT_EQ(sm["steps"], 50);
  EXPECT_EQ(sm["degraded_steps"], 40);
  EXPECT_EQ(sm["deterministic"], false);
  // The safe command: zero thrust, joint damping.
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(r.states[20].tau_applied()[static_cast<std::size_t>(i)], 0.0);
}

// The safe command rule of lockstep/protocol.hpp, shared with the harness: a command the law
// could not compute is never applied; the plant applies its safe command for that step, says so
// in the state's flags, and is not degraded (the controller answered).
TEST(PlantNode, AnInvalidCommandGetsTheSafeCommandForThatStep) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("plant-invalid");
  const PlantRun r = run_plant(dir, lease.domain(), write_scenario(dir, lease.domain()),
                               {"duration_s=0.05"}, always,
                               {.invalid = [](std::uint64_t k) { return k >= 10 && k < 20; }});
  ASSERT_EQ(r.exit_code, 0) << r.log;
  ASSERT_EQ(r.states.size(), 51u);
  for (std::size_t k = 1; k < r.states.size(); ++k) {
    const bool safe = k > 10 && k <= 20;  // state k carries command k - 1
    EXPECT_EQ(r.states[k].flags(), safe ? uvms::kStateSafeCommand : 0u) << "state " << k;
    uvms::Command c;
    fill_command(k - 1, c);
    c.tau()[0] = std::min(c.tau()[0], 2000.0);
    if (safe) {
      for (int i = 0; i < 6; ++i) {
        EXPECT_EQ(r.states[k].tau_applied()[static_cast<std::size_t>(i)], 0.0) << "state " << k;
      }
    } else {
      EXPECT_TRUE(same_bits(r.states[k].tau_applied(), c.tau())) << "state " << k;
    }
  }
  EXPECT_EQ(r.metrics["plant"]["invalid_commands"], 10);
  EXPECT_EQ(r.metrics["plant"]["safe_steps"], 10);
  EXPECT_EQ(r.metrics["summary"]["degraded_steps"], 0);
}

TEST(PlantNode, RealtimeWithoutControllerAppliesTheSafeCommandOnTheWallClock) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("plant-realtime-safe");
  const PlantRun r = run_plant(dir, lease.domain(), write_scenario(dir, lease.domain()),
                               {"clock=realtime", "duration_s=0.3", "dds.discovery_timeout_s=0.5"},
                               always, {.controller = false});
  ASSERT_EQ(r.exit_code, 0) << r.log;
  ASSERT_EQ(r.states.size(), 301u);
  for (std::size_t k = 1; k < r.states.size(); ++k) {
    // Safe and stale, and every command late (none came).
    EXPECT_EQ(r.states[k].flags(),
              uvms::kStateSafeCommand | uvms::kStateCommandStale | uvms::kStateCommandLate);
  }
  const auto& sm = r.metrics["summary"];
  EXPECT_EQ(sm["steps"], 300);
  EXPECT_EQ(sm["deterministic"], false);
  EXPECT_EQ(r.metrics["plant"]["stale_steps"], 300);
  EXPECT_EQ(sm["late_commands"], 300);
  const double wall = sm["wall_s"].get<double>();
  EXPECT_GT(wall, 0.29);
  EXPECT_LT(wall, 1.5);
}

// DEADLINE in realtime (realtime.deadline_periods = 2): periods without a command are counted
// at the plant's command reader (requested deadline): many more when the commands stop at state 100 of 500 than
// when every state is answered. (Fast DDS 2.9 counts a miss per timer event, so the count is
// not exactly the periods over 2; the comparison is what the test checks.)
TEST(PlantNode, RealtimeCountsTheMissedDeadlinesOfTheCommandStream) {
  ut::DomainLease lease;
  std::map<std::string, nlohmann::json> d;
  for (const bool stop : {false, true}) {
    const auto dir = ut::fresh_dir(stop ? "plant-deadline-stop" : "plant-deadline");
    const PlantRun r = run_plant(dir, lease.domain(), write_scenario(dir, lease.domain()),
                                 {"clock=realtime", "duration_s=0.5", "realtime.deadline_periods=2"},
                                 [stop](std::uint64_t k) { return !stop || k < 100; });
    ASSERT_EQ(r.exit_code, 0) << r.log;
    d[stop ? "stop" : "all"] = r.metrics["plant"]["loop"]["dds_deadline_missed"];
  }
  const auto missed = [&](const char* run) {
    return d[run]["requested"]["uvms/command"].get<double>();
  };
  std::cout << "[ figures  ] deadline misses, every state answered: " << d["all"]
            << "; commands stopped at 100: " << d["stop"] << "\n";
  EXPECT_GE(missed("stop"), 150.0);  // 400 periods without a command
  EXPECT_GE(missed("stop"), 3.0 * missed("all") + 50.0);
}

TEST(PlantNode, RealtimeAppliesTheNewestCommand) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("plant-realtime");
  const PlantRun r = run_plant(dir, lease.domain(), write_scenario(dir, lease.domain()),
                               {"clock=realtime", "duration_s=0.5"}, always);
  ASSERT_EQ(r.exit_code, 0) << r.log;
  ASSERT_EQ(r.states.size(), 501u);
  std::size_t answered = 0;
  for (std::size_t k = 1; k < r.states.size(); ++k) {
    uvms::Command c;
    fill_command(k - 1, c);
    c.tau()[0] = std::min(c.tau()[0], 2000.0);
    if (r.states[k].flags() == 0 && same_bits(r.states[k].tau_applied(), c.tau())) ++answered;
  }
  // Command k arrives within the period after state k (loopback), except on a loaded host.
  EXPECT_GT(answered, 250u) << r.metrics.dump();
  EXPECT_GT(r.metrics["summary"]["loop_latency_us"]["p50"].get<double>(), 0.0);
  EXPECT_LT(r.metrics["summary"]["loop_latency_us"]["p50"].get<double>(), 1000.0);
}

TEST(PlantNode, BadModelFileOrScenarioIsAOneLineErrorWithExitCode2) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("plant-bad");
  const fs::path bad_params = dir / "bad_params.yaml";
  std::ofstream(bad_params) << "vehicle:\n  mass: -1\n";
  struct Case {
    std::string name;
    fs::path params;
    std::vector<std::string> sets;
  };
  const std::vector<Case> cases{
      {"missing file", dir / "no_such_params.yaml", {}},
      {"bad values", bad_params, {}},
      {"bad scenario", ut::source_dir() / "model/uvms_params.yaml", {"plant.dt_s=0"}},
  };
  for (const auto& c : cases) {
    const auto sub = dir / std::to_string(&c - cases.data());
    fs::create_directories(sub);
    std::vector<std::string> argv{plant_bin(), "--scenario",
                                  write_scenario(sub, lease.domain(), c.params.string()).string()};
    for (const auto& s : c.sets) {
      argv.push_back("--set");
      argv.push_back(s);
    }
    ut::ChildProcess child(argv, sub / "plant.log");
    EXPECT_EQ(exit_code(child.wait(30s)), 2) << c.name;
    const std::string log = ut::read_file(sub / "plant.log");
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << c.name << ": " << log;
    EXPECT_EQ(log.rfind("uvms-plant: ", 0), 0u) << c.name << ": " << log;
  }
}

TEST(PlantNode, EstimateErrorIsTheRmsAgainstTheLumpedDisturbanceBySeq) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("plant-estimate");
  // Disturbance from t = 0 so that tau_l carries the external part too.
  const PlantRun r = run_plant(dir, lease.domain(), write_scenario(dir, lease.domain()),
                               {"duration_s=0.3",
                                "disturbance.steps=[{t_s: 0, value: [100, 0, "
                                "0, 0, 20, 0, 0, 5, 0, 0, 0, 0]}]"},
                               always, {.observer = true});
  ASSERT_EQ(r.exit_code, 0) << r.log;
  ASSERT_EQ(r.truths.size(), 300u);
  std::array<double, 12> sum{};
  for (std::size_t k = 0; k < r.truths.size(); ++k) {
    const uvms::Truth& t = r.truths[k];
    ASSERT_EQ(t.state_seq(), k);
    EXPECT_EQ(t.tau_ext()[0], 100.0);
    EXPECT_EQ(t.tau_ext()[7], 5.0);
    for (std::size_t i = 0; i < 12; ++i) {
      sum[i] += (kEstimate - t.tau_lumped()[i]) * (kEstimate - t.tau_lumped()[i]);
    }
  }
  const auto& rms = r.metrics["summary"]["estimate_error_rms"];
  ASSERT_TRUE(rms.is_array()) << r.metrics.dump();
  for (std::size_t i = 0; i < 12; ++i) {
    const double want = std::sqrt(sum[i] / 300.0);
    EXPECT_NEAR(rms[i].get<double>(), want, 1e-9 * std::max(1.0, want)) << "channel " << i;
  }
  EXPECT_EQ(r.metrics["plant"]["estimates_matched"], 300);
}

TEST(PlantNode, SigintStopsALockstepRunCleanly) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("plant-sigint");
  const PlantRun r = run_plant(dir, lease.domain(), write_scenario(dir, lease.domain()), {},
                               [](std::uint64_t) { return false; }, {.sigint_after_states = 1});
  EXPECT_EQ(r.exit_code, 0) << r.log;
  EXPECT_EQ(r.metrics["stopped_by_signal"], true);
  EXPECT_EQ(r.metrics["summary"]["deterministic"], false);
}

// Faults and realtime mode of the closed loop (DESIGN.md section 3: liveness, degraded mode;
// section 8: summary.json): plant, observer and controller run as real processes under
// uvms-compose on a leased private domain; a node is SIGKILLed mid-run and the run's figures
// (summary.json, DIR/metrics/NODE.json), the command and state flags and the nodes' health
// are checked. Short runs (4..6 s of sim time) with dds.liveness_timeout_s = 0.5.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "recorder/bag.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace ut = uvms::testing;
namespace ud = uvms::dds;

namespace {

// The grasp scenario's process order (deploy/scenarios/grasp.yaml).
constexpr const char* kObserverOptional = "processes.2.required=false";  // after recorder, plant
constexpr const char* kControllerOptional = "processes.3.required=false";

// SIGKILL `node` once the plant's state seq reaches at_seq.
struct Fault {
  std::string node;
  std::uint64_t at_seq = 0;
};

struct HealthSample {
  uvms::NodeState state;
  std::string text;
  std::uint64_t stale_inputs;
};

struct Outcome {
  fs::path out;  // the run folder
  int compose_exit = -1;
  std::string compose_log;
  nlohmann::json summary;
  bool killed = false;
  std::uint64_t kill_seq = 0;  // newest state seen when the signal was sent
  // What this process saw on the wire.
  std::uint64_t states = 0, newest_state = 0;
  std::uint64_t safe_states = 0, safe_states_before_kill = 0;
  std::uint64_t commands = 0, commands_after_kill = 0, newest_command = 0;
  std::uint64_t no_estimate_commands = 0;
  std::uint64_t first_no_estimate = std::numeric_limits<std::uint64_t>::max();
  std::map<std::string, std::vector<HealthSample>> health;
  std::map<std::uint64_t, uvms::DofVec> command_tau;  // by the state_seq it answers
  std::map<std::uint64_t, std::uint64_t> gains_seq;   // gains in use, by state_seq
  std::map<std::uint64_t, uvms::DofVec> applied_tau;  // state k: applied over step k-1

  // Steps k whose applied torque is the controller's answer to state k itself (lockstep: all
  // of them), over the steps where both are known.
  double on_time_fraction() const {
    std::uint64_t known = 0, on_time = 0;
    for (const auto& [k, tau] : command_tau) {
      const auto it = applied_tau.find(k + 1);
      if (it == applied_tau.end()) continue;
      ++known;
      if (it->second == tau) ++on_time;
    }
    return known == 0 ? 0.0 : static_cast<double>(on_time) / static_cast<double>(known);
  }
  // Steps whose applied torque was not the answer to their own state (the complement above).
  std::uint64_t late_steps() const {
    std::uint64_t late = 0;
    for (const auto& [k, tau] : command_tau) {
      const auto it = applied_tau.find(k + 1);
      if (it != applied_tau.end() && it->second != tau) ++late;
    }
    return late;
  }

  nlohmann::json metrics(const std::string& node) const {
    const std::string text = ut::read_file(out / "metrics" / (node + ".json"));
    return text.empty() ? nlohmann::json(nullptr) : nlohmann::json::parse(text);
  }
  bool saw_health(const std::string& node, uvms::NodeState state, const std::string& text) const {
    const auto it = health.find(node);
    if (it == health.end()) return false;
    for (const auto& h : it->second) {
      if (h.state == state && h.text.find(text) != std::string::npos) return true;
    }
    return false;
  }
  std::string health_trace(const std::string& node) const {
    std::string s;
    const auto it = health.find(node);
    if (it == health.end()) return node + ": no health seen";
    for (const auto& h : it->second) {
      s += node + ": state " + std::to_string(static_cast<int>(h.state)) + " '" + h.text + "'\n";
    }
    return s;
  }
};

// j[key], or null if j is not an object or has no such key (const operator[] would assert).
const nlohmann::json& field(const nlohmann::json& j, const std::string& key) {
  static const nlohmann::json null_value;
  if (!j.is_object()) return null_value;
  const auto it = j.find(key);
  return it == j.end() ? null_value : *it;
}

// The processes.NODE block of summary.json.
const nlohmann::json& process(const nlohmann::json& summary, const std::string& node) {
  return field(field(summary, "processes"), node);
}

// A JSON number as double; NaN if missing or not a number.
double num(const nlohmann::json& j, const std::string& key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return j[key].get<double>();
}

std::uint64_t count(const nlohmann::json& j, const std::string& key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number_unsigned()) return ~0ULL;
  return j[key].get<std::uint64_t>();
}

// Runs grasp.yaml through uvms-compose with `sets` (after the common ones), recording
// uvms/state, uvms/command and uvms/health, and applies `fault` if any.
Outcome run(const std::string& tag, const std::vector<std::string>& sets,
            const std::optional<Fault>& fault = std::nullopt) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir(tag);
  Outcome o;
  o.out = dir / "run";
  ud::Participant p(ut::participant_options(lease.domain(), "faults-test"));
  ud::Reader<uvms::State> states(p, ud::topics::kState, ud::topics::kState.reader_all_profile);
  ud::Reader<uvms::Command> commands(p, ud::topics::kCommand,
                                     ud::topics::kCommand.reader_all_profile);
  ud::Reader<uvms::Health> health(p, ud::topics::kHealth, ud::topics::kHealth.reader_all_profile);
  // A gains reader too: the optimiser waits for as many gains readers as the plant waits for
  // state readers (this test is one of those) before its first solution.
  ud::Reader<uvms::Gains> gains(p, ud::topics::kGains, ud::topics::kGains.reader_all_profile);
  std::vector<std::string> argv{(ut::bin_dir() / "uvms-compose").string(),
                                "up",
                                (ut::source_dir() / "deploy/scenarios/grasp.yaml").string(),
                                "--out",
                                o.out.string(),
                                "--domain",
                                std::to_string(lease.domain()),
                                "--quiet",
                                "--timeout",
                                "90",
                                // this test's state reader, besides the graph's
                                "--set",
                                "plant.extra_state_readers=1",
                                "--set",
                                "recorder.plots=false",
                                "--set",
                                "dds.liveness_timeout_s=0.5",
                                // the observer and controller faults run on fixed gains
                                "--set",
                                "optimizer.instances=0",
                                "--set",
                                "dds.vendor=" + ut::test_vendor_name()};
  for (const auto& s : sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  const fs::path log = dir / "compose.log";
  ut::ChildProcess compose(argv, log);

  auto drain = [&] {
    states.take_all([&](const uvms::State& s) {
      ++o.states;
      o.newest_state = std::max(o.newest_state, s.seq());
      o.applied_tau[s.seq()] = s.tau_applied();
      if ((s.flags() & uvms::kStateSafeCommand) != 0) {
        ++o.safe_states;
        if (!o.killed) ++o.safe_states_before_kill;
      }
    });
    commands.take_all([&](const uvms::Command& c) {
      ++o.commands;
      o.newest_command = std::max(o.newest_command, c.state_seq());
      o.command_tau[c.state_seq()] = c.tau();
      o.gains_seq[c.state_seq()] = c.gains_seq();
      if (o.killed && c.state_seq() > o.kill_seq) ++o.commands_after_kill;
      if ((c.flags() & uvms::kCommandNoEstimate) != 0) {
        ++o.no_estimate_commands;
        o.first_no_estimate = std::min(o.first_no_estimate, c.state_seq());
      }
    });
    gains.take_all([](const uvms::Gains&) {});
    health.take_all([&](const uvms::Health& h) {
      auto& v = o.health[h.node().to_string()];
      HealthSample sample{h.node_state(), h.text().to_string(), h.stale_inputs()};
      if (v.empty() || v.back().state != sample.state || v.back().text != sample.text) {
        v.push_back(std::move(sample));
      }
    });
  };

  const auto deadline = std::chrono::steady_clock::now() + 120s;
  std::optional<int> status;
  while (!status && std::chrono::steady_clock::now() < deadline) {
    drain();
    if (fault && !o.killed && o.states > 0 && o.newest_state >= fault->at_seq) {
      const auto pids =
          ut::processes_matching((o.out / "metrics" / (fault->node + ".json")).string());
      EXPECT_EQ(pids.size(), 1u) << "processes of " << fault->node;
      for (const pid_t pid : pids) ::kill(pid, SIGKILL);
      o.killed = !pids.empty();
      o.kill_seq = o.newest_state;
    }
    status = compose.wait(0ms);
    if (!status) states.wait(10ms);
  }
  std::this_thread::sleep_for(200ms);
  drain();
  if (status && WIFEXITED(*status)) o.compose_exit = WEXITSTATUS(*status);
  o.compose_log = ut::read_file(log);
  const std::string text = ut::read_file(o.out / "summary.json");
  if (!text.empty()) o.summary = nlohmann::json::parse(text);
  if (fault) {
    EXPECT_TRUE(o.killed) << "the run ended before state " << fault->at_seq;
  }
  return o;
}

// The checks every run must pass: compose completed, the plant ran every step.
void expect_completed(const Outcome& o, std::uint64_t steps) {
  EXPECT_EQ(o.compose_exit, 0) << o.compose_log;
  EXPECT_EQ(o.summary.value("outcome", ""), "completed") << o.compose_log;
  EXPECT_EQ(count(o.summary, "steps"), steps);
  EXPECT_EQ(count(field(o.metrics("plant"), "summary"), "steps"), steps);
  EXPECT_DOUBLE_EQ(num(o.summary, "sim_duration_s"), static_cast<double>(steps) * 1e-3);
  EXPECT_EQ(count(o.summary, "tau_limit_violations"), 0u);
  EXPECT_EQ(process(o.summary, "plant").value("exit_code", -1), 0);
}

void expect_killed(const Outcome& o, const std::string& node) {
  ASSERT_TRUE(o.killed);
  EXPECT_EQ(process(o.summary, node).value("signal", 0), SIGKILL) << field(o.summary, "processes");
  EXPECT_EQ(process(o.summary, node).value("metrics", ""), "missing");
}

// The controller's own figures of an observer fault (its metrics file, "summary" block).
void expect_controller_degraded(const Outcome& o) {
  const nlohmann::json c = o.metrics("controller");
  ASSERT_TRUE(c.is_object()) << "no metrics/controller.json";
  const std::uint64_t degraded = count(field(c, "summary"), "degraded_steps");
  EXPECT_GT(degraded, 0u);
  EXPECT_NE(degraded, ~0ULL);
  EXPECT_EQ(field(c, "summary").value("deterministic", true), false);
  // Every degraded step is a command flagged "no estimate", and none before the kill. Counted
  // in the run's recording (the recorder matched the controller before its first command;
  // this test's own reader may match later under load and miss the first ones).
  // A realtime observer that starts late leaves the first commands without an estimate too:
  // those before the first estimated command after state 0 (which never waits for one) are
  // start-up, not the fault.
  // In lockstep a missing estimate k-1 means the last valid one for dds.liveness_timeout_s of
  // states (flagged degraded only), then tau_c = 0 (flagged no estimate): both are degraded.
  std::uint64_t flagged = 0, stale = 0;
  std::map<std::uint64_t, bool> no_estimate;  // by state seq
  uvms::bag::BagReader bag(o.out / "run.db");
  bag.for_each(bag.topic("uvms/command").id, [&](const uvms::bag::Row& row) {
    uvms::Command cmd;
    if (ud::deserialize(row.payload.data(), row.payload.size(), cmd)) {
      const bool f = (cmd.flags() & uvms::kCommandNoEstimate) != 0;
      no_estimate[cmd.state_seq()] = f;
      flagged += f ? 1 : 0;
      stale += !f && (cmd.flags() & uvms::kCommandDegraded) != 0 ? 1 : 0;
    }
    return true;
  });
  std::uint64_t first_flagged = std::numeric_limits<std::uint64_t>::max();
  bool estimated = false;
  for (const auto& [seq, f] : no_estimate) {
    estimated = estimated || (!f && seq > 0);
    if (estimated && f) {
      first_flagged = seq;
      break;
    }
  }
  EXPECT_EQ(flagged + stale, degraded) << flagged << " no estimate, " << stale << " stale";
  EXPECT_GE(first_flagged, o.kill_seq);
  EXPECT_LE(o.no_estimate_commands, flagged);  // what this test saw live is a subset
  EXPECT_TRUE(o.saw_health("controller", uvms::NODE_DEGRADED, "no uvms/estimate"))
      << o.health_trace("controller");
  EXPECT_TRUE(std::isfinite(num(o.summary, "ee_error_final_m")));
  EXPECT_TRUE(std::isfinite(num(o.summary, "ee_error_max_m")));
  std::cout << "[ figures  ] controller degraded_steps " << degraded << ", commands seen "
            << o.commands << " (" << o.no_estimate_commands << " no-estimate), plant safe steps "
            << count(field(o.metrics("plant"), "plant"), "safe_steps") << ", plant stale commands "
            << count(field(o.metrics("plant"), "plant"), "stale_commands") << ", plant ack_timeouts "
            << count(field(o.metrics("plant"), "plant"), "ack_timeouts") << ", controller steps "
            << count(field(o.metrics("controller"), "controller"), "steps") << ", ee_error_final_m "
            << num(o.summary, "ee_error_final_m") << ", ee_error_max_m "
            << num(o.summary, "ee_error_max_m") << ", wall_s " << num(o.summary, "wall_s")
            << ", kill at state " << o.kill_seq << "\n";
}

Outcome observer_killed_lockstep(const std::string& tag, std::uint64_t at_seq) {
  return run(tag, {"duration_s=6", kObserverOptional}, Fault{"observer", at_seq});
}

Outcome observer_killed_realtime(const std::string& tag) {
  return run(tag, {"clock=realtime", "duration_s=5", kObserverOptional},
             Fault{"observer", 1500});
}

}  // namespace

// 1. The observer dies in lockstep: the controller waits dds.liveness_timeout_s for the
// estimate, then runs with tau_c = 0 (flags kCommandNoEstimate), counts the degraded steps,
// and the run completes, marked not deterministic.
TEST(Faults, ObserverKilledInLockstepTheControllerDegradesAndTheRunCompletes) {
  const Outcome o = observer_killed_lockstep("faults-observer-lockstep", 3000);
  expect_completed(o, 6000);
  expect_killed(o, "observer");
  EXPECT_EQ(o.summary.value("deterministic", true), false);
  expect_controller_degraded(o);
  EXPECT_EQ(o.safe_states_before_kill, 0u);
}

// The same fault must not cost the plant its controller: with tau_c = 0 the controller still
// answers every state in time, so the plant applies the controller's commands, not its safe
// command, and the end effector stays near the path (a healthy 6 s run: 6 mm max; tau_c = 0
// from t = 1.5 s with the fix below, measured: 0 safe steps, 83 mm max after the 200 N step
// at t = 5 s; the plant on its safe command: 1.8 m).
// Guards a fixed node bug. Before the fix, after the first 0.5 s estimate timeout (equal to the plant's
// command timeout, so the plant times out too) the controller still waits 2 dt + 2 ms = 4 ms
// of wall time per state for the missing estimate, while the degraded plant waits only 1 ms
// per step: the controller falls ever further behind, its commands arrive stale, and the plant
// runs on its safe command to the end (measured, kill at state 1500: 4498 of the 4500 later
// steps safe, ~1450 stale commands, controller answered ~3830 states, ee_error_final_m 1.77,
// wall 11 s for 6 s of sim). In one run out of ~8 a 0.5 s acknowledgement stall of the plant
// let the controller catch up: 498 safe steps, then 4 ms per step (wall 22 s, ee max 0.46 m).
// Fix validated on a scratch copy: 0 safe steps, 6000 steps answered, ee max 0.083 m.
TEST(Faults, ObserverKilledInLockstepThePlantKeepsTheControllersCommands) {
  const Outcome o = observer_killed_lockstep("faults-observer-lockstep-control", 1500);
  expect_completed(o, 6000);
  expect_killed(o, "observer");
  expect_controller_degraded(o);
  const nlohmann::json plant = o.metrics("plant");
  // At most the step or two around the estimate timeout may miss the controller.
  EXPECT_LE(count(field(plant, "plant"), "safe_steps"), 5u);
  EXPECT_LE(count(field(plant, "summary"), "degraded_steps"), 5u);
  EXPECT_LE(o.safe_states, 5u);
  EXPECT_LT(num(o.summary, "ee_error_max_m"), 0.25);
  // The controller answered every state up to the end.
  EXPECT_EQ(count(field(o.metrics("controller"), "controller"), "steps"), 6000u);
}

// 2. The observer dies in realtime: the controller's fixed-rate loop keeps answering the
// newest state to the end of the run.
TEST(Faults, ObserverKilledInRealtimeTheControllerKeepsRunning) {
  const Outcome o = observer_killed_realtime("faults-observer-realtime");
  expect_completed(o, 5000);
  expect_killed(o, "observer");
  EXPECT_EQ(o.summary.value("deterministic", true), false);
  EXPECT_EQ(process(o.summary, "controller").value("exit_code", -1), 0);
  // Commands kept coming after the kill, up to the last steps of the run.
  EXPECT_GT(o.commands_after_kill, (5000 - o.kill_seq) / 2) << "kill at " << o.kill_seq;
  EXPECT_GE(o.newest_command, 4900u);
  EXPECT_TRUE(std::isfinite(num(o.summary, "ee_error_final_m")));
  std::cout << "[ figures  ] realtime, observer killed at state " << o.kill_seq
            << ": commands after the kill " << o.commands_after_kill << ", no-estimate "
            << o.no_estimate_commands << ", controller degraded_steps "
            << count(field(o.metrics("controller"), "summary"), "degraded_steps")
            << ", deadline_misses " << count(o.summary, "deadline_misses")
            << ", ee_error_final_m " << num(o.summary, "ee_error_final_m") << "\n";
}

// ... and it must notice: tau_c = 0 (flags kCommandNoEstimate), degraded steps counted,
// health degraded. Guards a fixed node bug: in realtime the controller took
// ring_.newest(), the newest estimate ever received, with no age check: once the observer is
// dead it applies the last estimate forever (measured: observer killed at t = 1.8 s, 3.2 s of
// stale estimate, degraded_steps 0, no kCommandNoEstimate flag, health never degraded).
TEST(Faults, ObserverKilledInRealtimeTheControllerRunsDegraded) {
  const Outcome o = observer_killed_realtime("faults-observer-realtime-degraded");
  expect_completed(o, 5000);
  expect_killed(o, "observer");
  EXPECT_EQ(o.summary.value("deterministic", true), false);
  expect_controller_degraded(o);
  // Degraded from within dds.liveness_timeout_s (0.5 s = 500 steps) of the kill to the end.
  EXPECT_LE(o.first_no_estimate, o.kill_seq + 700);
  EXPECT_GE(count(field(o.metrics("controller"), "summary"), "degraded_steps"),
            (5000 - o.kill_seq - 700) / 2);
}

// 3. A healthy realtime run: the figures of the realtime loop are in summary.json.
TEST(Faults, RealtimeRunReportsDeadlineMissesAndLoopLatency) {
  const Outcome o = run("faults-realtime", {"clock=realtime", "duration_s=5"});
  expect_completed(o, 5000);
  const auto& s = o.summary;
  EXPECT_EQ(s.value("clock", ""), "realtime");
  EXPECT_EQ(s.value("deterministic", true), false);  // realtime runs never are
  ASSERT_TRUE(s.contains("deadline_misses") && s["deadline_misses"].is_number_unsigned()) << s;
  // A controller deadline miss is a period whose work ended after the next tick (its command
  // may still have reached the plant in time); late commands are counted by the plant below.
  EXPECT_LE(count(s, "deadline_misses"), 5000u);
  ASSERT_TRUE(s.contains("loop_latency_us") && s["loop_latency_us"].is_object()) << s;
  const auto& lat = field(s, "loop_latency_us");
  const double p50 = num(lat, "p50"), p99 = num(lat, "p99"), max = num(lat, "max");
  ASSERT_TRUE(std::isfinite(p50) && std::isfinite(p99) && std::isfinite(max)) << lat;
  EXPECT_GT(p50, 0.0);
  EXPECT_LE(p50, p99);
  EXPECT_LE(p99, max);
  ASSERT_TRUE(s.contains("degraded_steps") && s["degraded_steps"].is_number_unsigned()) << s;
  EXPECT_EQ(count(s, "degraded_steps"), 0u);
  EXPECT_EQ(count(field(o.metrics("plant"), "summary"), "degraded_steps"), 0u);
  const double ee = num(s, "ee_error_final_m");
  EXPECT_TRUE(std::isfinite(ee));
  EXPECT_LT(ee, 0.1);  // measured 0.4..31 mm, depending on load and phase; lockstep: 1 mm
  // The states flag every step the plant ran on its safe command (no fresh command).
  EXPECT_EQ(o.safe_states, count(field(o.metrics("plant"), "plant"), "stale_steps"));
  // Paced on the wall clock: never ahead, and only behind if the machine stalls.
  EXPECT_GT(num(s, "real_time_factor"), 0.7);
  EXPECT_LT(num(s, "real_time_factor"), 1.02);
  // Late commands (command k not at the plant by tick k + 1): counted by the plant, and each
  // one flags the state that follows it (kStateCommandLate) in the recording.
  const nlohmann::json psum = field(o.metrics("plant"), "summary");
  const std::uint64_t late = count(psum, "late_commands");
  ASSERT_NE(late, ~0ULL) << psum;
  EXPECT_DOUBLE_EQ(num(s, "late_commands_share"), static_cast<double>(late) / 5000.0);
  std::uint64_t flagged = 0;
  uvms::bag::BagReader bag(o.out / "run.db");
  bag.for_each(bag.topic("uvms/state").id, [&](const uvms::bag::Row& row) {
    uvms::State st;
    if (ud::deserialize(row.payload.data(), row.payload.size(), st)) {
      flagged += (st.flags() & uvms::kStateCommandLate) != 0 ? 1 : 0;
    }
    return true;
  });
  EXPECT_EQ(flagged, late);
  // What this test saw: a step whose applied torque is not the answer to its own state is a
  // late command (the plant held the one before); the test may miss some of either.
  EXPECT_LE(o.late_steps(), late);
  // The nodes ran on the policies uvms-compose gives them by default (where permitted).
  if (o.compose_log.find("SCHED_FIFO refused") == std::string::npos) {
    for (const char* node : {"plant", "observer", "controller"}) {
      EXPECT_EQ(field(o.metrics(node), "sched").value("policy", ""), "fifo") << node;
      EXPECT_EQ(field(o.metrics(node), "sched").value("mlockall", false), true) << node;
    }
  }
  const nlohmann::json plant = field(o.metrics("plant"), "plant");
  std::cout << "[ figures  ] realtime healthy: late commands " << late << ", on time " << o.on_time_fraction()
            << ", loop_latency_us p50 " << p50 << " p99 " << p99
            << " max " << max << ", deadline_misses (controller) "
            << count(s, "deadline_misses") << ", plant deadline_misses "
            << count(plant, "deadline_misses") << ", plant stale_steps "
            << count(plant, "stale_steps") << ", degraded_steps " << count(s, "degraded_steps")
            << ", ee_error_final_m " << ee << ", real_time_factor "
            << num(s, "real_time_factor") << "\n";
}

// 4. The controller dies in lockstep: the plant waits dds.liveness_timeout_s, goes degraded,
// applies its safe command (state flags kStateSafeCommand) on every later step at one period
// per step, and completes; the run is not deterministic.
TEST(Faults, ControllerKilledInLockstepThePlantRunsItsSafeCommandAndCompletes) {
  const Outcome o = run("faults-controller-lockstep", {"duration_s=4", kControllerOptional},
                        Fault{"controller", 1000});
  expect_completed(o, 4000);
  expect_killed(o, "controller");
  EXPECT_EQ(o.summary.value("deterministic", true), false);
  const nlohmann::json plant = o.metrics("plant");
  ASSERT_TRUE(plant.is_object());
  EXPECT_EQ(field(plant, "summary").value("deterministic", true), false);
  const std::uint64_t degraded = count(field(plant, "summary"), "degraded_steps");
  const std::uint64_t safe = count(field(plant, "plant"), "safe_steps");
  // The kill was sent at state kill_seq; a few more states may have been answered.
  EXPECT_GE(degraded, 4000 - o.kill_seq - 100) << "kill at " << o.kill_seq;
  EXPECT_LE(degraded, 4000 - o.kill_seq);
  EXPECT_EQ(safe, degraded);
  EXPECT_EQ(count(o.summary, "degraded_steps"), degraded);  // the only figure left
  // The states tell it too: safe only after the kill, then one per degraded step.
  EXPECT_EQ(o.safe_states_before_kill, 0u);
  EXPECT_EQ(o.safe_states, degraded);
  EXPECT_LE(o.newest_command, o.kill_seq + 100);
  EXPECT_EQ(o.on_time_fraction(), 1.0);  // lockstep: every command applied to its own step
  EXPECT_TRUE(o.saw_health("plant", uvms::NODE_DEGRADED, "safe command")) << o.health_trace("plant");
  std::cout << "[ figures  ] controller killed at state " << o.kill_seq << ": plant degraded "
            << degraded << ", safe " << safe << ", ack_timeouts "
            << count(field(plant, "plant"), "ack_timeouts") << ", wall_s " << num(o.summary, "wall_s")
            << "\n";
}

// 5a. An optimiser that solves slower than optimizer.timeout_s but stays alive (lockstep): its
// DDS liveliness holds, so the controller and the observer wait for every period's gains
// (counted as slow periods), never count it lost, and the run stays deterministic.
TEST(Faults, SlowOptimizerIsWaitedForAndNotCountedDead) {
  const Outcome o = run("faults-slow-optimizer",
                        {"duration_s=1", "optimizer.instances=1", "optimizer.timeout_s=0.02",
                         "optimizer.max_evals=60000"});
  expect_completed(o, 1000);
  const nlohmann::json opt = field(o.metrics("optimizer"), "optimizer");
  // The solves really were slower than the timeout.
  EXPECT_GT(num(field(opt, "solve_ms"), "p50"), 20.0) << opt;
  const nlohmann::json c = field(o.metrics("controller"), "controller");
  const nlohmann::json obs = field(o.metrics("observer"), "observer");
  EXPECT_EQ(count(c, "gains_late_periods"), 0u) << c;
  EXPECT_GE(count(c, "gains_slow_periods"), 5u) << c;
  EXPECT_EQ(count(obs, "gains_late_periods"), 0u) << obs;
  EXPECT_EQ(count(field(o.metrics("controller"), "summary"), "degraded_steps"), 0u);
  EXPECT_EQ(o.summary.value("deterministic", false), true);
  EXPECT_GE(count(o.summary, "gains_updates"), 5u);
  std::cout << "[ figures  ] slow optimiser: solve_ms p50 " << num(field(opt, "solve_ms"), "p50")
            << " against timeout 20 ms, slow periods " << count(c, "gains_slow_periods")
            << ", late periods " << count(c, "gains_late_periods") << ", gains_updates "
            << count(o.summary, "gains_updates") << "\n";
}

// 5. The optimiser dies mid-run (lockstep, restart on-failure as grasp.yaml has it): the
// controller keeps the last gains (never the defaults again), reports degraded and the run is
// not deterministic; the restarted optimiser publishes again and the controller switches to
// its gains.
TEST(Faults, OptimizerKilledTheControllerKeepsItsGainsAndUsesTheRestartedOne) {
  const Outcome o = run("faults-optimizer-lockstep",
                        {"duration_s=12", "optimizer.instances=1", "optimizer.timeout_s=1"},
                        Fault{"optimizer", 2000});
  expect_completed(o, 12000);
  ASSERT_TRUE(o.killed);
  // The restarted process finished normally: the run records the restart.
  EXPECT_EQ(process(o.summary, "optimizer").value("restarts", 0), 1) << field(o.summary, "processes");
  EXPECT_EQ(o.summary.value("deterministic", true), false);
  const nlohmann::json c = o.metrics("controller");
  ASSERT_TRUE(c.is_object());
  EXPECT_GE(count(field(c, "controller"), "gains_late_periods"), 1u);
  // The controller counts its degraded steps itself. Its DEGRADED health sample is also seen
  // unless the outage was short: uvms/health keeps one sample per node (KEEP_LAST 1), so a
  // DEGRADED that a RUNNING replaced within a few steps can be superseded before a lost
  // datagram is repaired (the restarted optimiser is often back within ~10 steps of the
  // timeout now that discovery takes 100 ms).
  const std::uint64_t degraded = count(field(c, "summary"), "degraded_steps");
  EXPECT_GE(degraded, 1u);
  if (degraded > 200) {
    EXPECT_TRUE(o.saw_health("controller", uvms::NODE_DEGRADED, "no optimiser gains"))
        << o.health_trace("controller");
  }
  // Gains in use along the run: optimised before the kill, kept (never 0 again) through the
  // outage, newer ones after the restart.
  std::uint64_t at_kill = 0, last = 0;
  bool nonzero = false, fell_back = false;
  for (const auto& [k, g] : o.gains_seq) {
    if (g != 0) nonzero = true;
    if (nonzero && g == 0) fell_back = true;
    if (k <= o.kill_seq) at_kill = g;
    last = g;
  }
  EXPECT_GT(at_kill, 0u) << "no optimised gains before the kill";
  EXPECT_FALSE(fell_back);
  EXPECT_GT(last, at_kill) << "the restarted optimiser's gains were not used";
  std::cout << "[ figures  ] optimizer killed at state " << o.kill_seq << ": gains seq at kill "
            << at_kill << ", last " << last << ", late periods "
            << count(field(c, "controller"), "gains_late_periods")
            << ", controller degraded_steps " << degraded << ", gains_updates "
            << count(o.summary, "gains_updates") << ", wall_s " << num(o.summary, "wall_s")
            << "\n";
}

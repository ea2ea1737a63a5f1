// The closed loop over DDS: plant, observer, controller and optimiser instances as separate
// processes in lockstep, against the in-process harness (DESIGN.md section 3: bit-identical),
// and the optimiser islands' migration through uvms/gains.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "config/loader.hpp"
#include "dds/endpoint.hpp"
#include "sim/simulation.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace ut = uvms::testing;
namespace ud = uvms::dds;

namespace {

struct Recording {
  std::map<std::uint64_t, uvms::State> states;
  std::map<std::uint64_t, uvms::Command> commands;
  std::map<std::pair<std::uint64_t, std::uint32_t>, double> gains_cost;  // (period, instance)
  std::map<std::pair<std::uint64_t, std::uint32_t>, bool> gains_feasible;
  int compose_exit = -1;
  nlohmann::json summary;
};

// Runs the grasp scenario through uvms-compose on a private domain while this process
// records uvms/state and uvms/command.
Recording run_dds(const std::vector<std::string>& sets, const std::string& tag,
                  const fs::path& scenario = ut::source_dir() / "deploy/scenarios/grasp.yaml",
                  ud::Vendor vendor = ud::Vendor::kFastdds) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir(tag);
  Recording rec;
  ud::Participant p({.domain = lease.domain(),
                     .vendor = vendor,
                     .profiles_file = ut::profiles_file(),
                     .cyclone_config_file = ut::cyclone_config_file(),
                     .name = "closed-loop-test"});
  // Every state and command from the first (the recorder's profile: the writers' history
  // covers what they sent before this reader had matched them).
  ud::Reader<uvms::State> states(p, ud::topics::kState, "stream_reader_history");
  ud::Reader<uvms::Command> commands(p, ud::topics::kCommand, "stream_reader_history");
  ud::Reader<uvms::Gains> gains(p, ud::topics::kGains, ud::topics::kGains.reader_all_profile);
  std::vector<std::string> argv{(ut::bin_dir() / "uvms-compose").string(), "up",
                                scenario.string(),
                                "--out", (dir / "run").string(), "--domain",
                                std::to_string(lease.domain()), "--quiet",
                                "--set", "plant.extra_state_readers=1",  // this test
                                "--set", "recorder.plots=false"};
  for (const auto& s : sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  ut::ChildProcess compose(argv, dir / "compose.log");
  const auto deadline = std::chrono::steady_clock::now() + 240s;
  std::optional<int> status;
  while (!status && std::chrono::steady_clock::now() < deadline) {
    states.take_all([&](const uvms::State& s) { rec.states[s.seq()] = s; });
    commands.take_all([&](const uvms::Command& c) { rec.commands[c.state_seq()] = c; });
    gains.take_all([&](const uvms::Gains& g) {
      rec.gains_cost[{g.period_index(), g.instance()}] = g.cost();
      rec.gains_feasible[{g.period_index(), g.instance()}] = g.feasible();
    });
    status = compose.wait(0ms);
    if (!status) states.wait(50ms);
  }
  std::this_thread::sleep_for(200ms);
  states.take_all([&](const uvms::State& s) { rec.states[s.seq()] = s; });
  commands.take_all([&](const uvms::Command& c) { rec.commands[c.state_seq()] = c; });
  if (status && WIFEXITED(*status)) rec.compose_exit = WEXITSTATUS(*status);
  std::ifstream f(dir / "run" / "summary.json");
  if (f) rec.summary = nlohmann::json::parse(f);
  if (rec.compose_exit != 0) ADD_FAILURE() << ut::read_file(dir / "compose.log");
  return rec;
}

void expect_identical_to_harness(
    const Recording& rec, const std::vector<std::string>& sets,
    const fs::path& file = ut::source_dir() / "deploy/scenarios/grasp.yaml") {
  const auto scenario = uvms::config::load_scenario(file, sets);
  uvms::sim::Simulation sim(scenario);
  std::uint64_t compared = 0, measured = 0;
  while (!sim.done()) {
    const auto& v = sim.step();
    const auto sit = rec.states.find(v.k);
    const auto cit = rec.commands.find(v.k);
    ASSERT_NE(sit, rec.states.end()) << "state " << v.k << " not recorded";
    ASSERT_NE(cit, rec.commands.end()) << "command " << v.k << " not recorded";
    for (int i = 0; i < 12; ++i) {
      const auto j = static_cast<std::size_t>(i);
      ASSERT_EQ(sit->second.q()[j], v.state->q(i)) << "q[" << i << "] at k = " << v.k;
      ASSERT_EQ(sit->second.dq()[j], v.state->dq(i)) << "dq[" << i << "] at k = " << v.k;
      ASSERT_EQ(cit->second.tau()[j], v.command->tau_body(i)) << "tau[" << i << "] at k = " << v.k;
      ASSERT_EQ(sit->second.tau_applied()[j], v.state->tau_applied(i)) << "tau_applied[" << i << "]";
      ASSERT_EQ(sit->second.tau_commanded()[j], v.state->tau_commanded(i))
          << "tau_commanded[" << i << "]";
    }
    if (v.state->q != v.true_state->q) ++measured;
    ++compared;
  }
  EXPECT_EQ(compared, rec.commands.size());
  if (scenario.sensors.enabled) {
    EXPECT_GT(measured, compared / 2) << "uvms/state should carry the sensors' readings";
  } else {
    EXPECT_EQ(measured, 0U) << "sensors off: uvms/state is the true state";
  }
  // The summaries agree too, to the last bit (the share comes from the same histogram).
  const auto h = sim.summary();
  if (rec.summary.contains("ee_error_rms_m")) {
    EXPECT_EQ(rec.summary["ee_error_rms_m"].get<double>(), h.ee_error_rms_m);
  }
  if (rec.summary.contains("hinf_torque_share")) {
    EXPECT_EQ(rec.summary["hinf_torque_share"]["p50"].get<double>(), h.hinf_share_p50);
    EXPECT_EQ(rec.summary["hinf_torque_share"]["max"].get<double>(), h.hinf_share_max);
  }
}

}  // namespace

// With seeded noise and a sinusoid on every channel (the harness and uvms-plant must seed the
// disturbance generator the same way).
TEST(ClosedLoop, LockstepOverDdsIsBitIdenticalToTheInProcessHarnessAndRepeats) {
  const std::vector<std::string> sets{
      "duration_s=2", "disturbance.noise_std=[5, 5, 5, 2, 2, 2, 1, 1, 1, 1, 1, 1]",
      "disturbance.sine_amplitude=[20, 20, 20, 5, 5, 5, 2, 2, 2, 2, 2, 2]",
      "disturbance.sine_frequency_hz=0.5"};
  const Recording a = run_dds(sets, "closed-loop-a");
  ASSERT_EQ(a.compose_exit, 0);
  EXPECT_EQ(a.summary.value("deterministic", false), true);
  EXPECT_EQ(a.summary.value("degraded_steps", -1), 0);
  EXPECT_GT(a.summary.value("gains_updates", 0), 0) << "the optimiser's gains were not applied";
  expect_identical_to_harness(a, sets);
  const Recording b = run_dds(sets, "closed-loop-b");
  ASSERT_EQ(b.compose_exit, 0);
  ASSERT_EQ(a.commands.size(), b.commands.size());
  for (const auto& [k, c] : a.commands) {
    ASSERT_EQ(c.tau(), b.commands.at(k).tau()) << "k = " << k;
  }
}

// Sensors (noise, bias walk, quantisation, rates, delays) and actuator dynamics in the plant:
// still bit-identical, with the measured state on uvms/state and the optimiser in the loop.
TEST(ClosedLoop, WithSensorsAndActuatorsLockstepOverDdsIsBitIdenticalToTheHarness) {
  const fs::path file = ut::source_dir() / "deploy/scenarios/grasp-sensors.yaml";
  const std::vector<std::string> sets{"duration_s=2",
                                      "actuators.rate_limit=[3e4, 3e4, 3e4, 3e4, 3e4, 3e4, "
                                      "2e4, 2e4, 2e4, 2e4, 2e4, 2e4]"};
  const Recording a = run_dds(sets, "closed-loop-sensors", file);
  ASSERT_EQ(a.compose_exit, 0);
  EXPECT_EQ(a.summary.value("deterministic", false), true);
  EXPECT_GT(a.summary.value("gains_updates", 0), 0) << "the optimiser's gains were not applied";
  expect_identical_to_harness(a, sets, file);
}

// The default vendor is Cyclone DDS (the tests above, read over Fast DDS); here the whole
// graph on Fast DDS, read over Cyclone: the same figures as the harness to the last bit.
TEST(ClosedLoop, OnFastDdsLockstepIsBitIdenticalToTheHarness) {
  const std::vector<std::string> sets{"duration_s=2", "dds.vendor=fastdds"};
  const Recording a = run_dds(sets, "closed-loop-fastdds", ut::source_dir() / "deploy/scenarios/grasp.yaml",
                              ud::Vendor::kCyclonedds);
  ASSERT_EQ(a.compose_exit, 0);
  EXPECT_EQ(a.summary.value("deterministic", false), true);
  EXPECT_EQ(a.summary.value("degraded_steps", -1), 0);
  EXPECT_GT(a.summary.value("gains_updates", 0), 0) << "the optimiser's gains were not applied";
  expect_identical_to_harness(a, sets);
}

// The shipped mixed graph: plant and recorder on Cyclone, the loop nodes on Fast DDS (this test
// reads it over Cyclone too).
TEST(ClosedLoop, MixedVendorGraphIsBitIdenticalToTheHarness) {
  const fs::path file = ut::source_dir() / "deploy/scenarios/grasp-mixed.yaml";
  const std::vector<std::string> sets{"duration_s=2"};
  const Recording a = run_dds(sets, "closed-loop-mixed", file, ud::Vendor::kCyclonedds);
  ASSERT_EQ(a.compose_exit, 0);
  EXPECT_EQ(a.summary.value("deterministic", false), true);
  EXPECT_EQ(a.summary.value("degraded_steps", -1), 0);
  EXPECT_GT(a.summary.value("gains_updates", 0), 0) << "the optimiser's gains were not applied";
  EXPECT_EQ(a.summary["recording_check"].value("ok", false), true) << a.summary["recording_check"];
  expect_identical_to_harness(a, sets, file);
}

TEST(ClosedLoop, TwoOptimiserIslandsOverDdsAreBitIdenticalToTheHarness) {
  const std::vector<std::string> sets{"duration_s=1.5", "optimizer.instances=2",
                                      "optimizer.max_evals=5000"};
  const Recording a = run_dds(sets, "closed-loop-islands");
  ASSERT_EQ(a.compose_exit, 0);
  EXPECT_EQ(a.summary.value("deterministic", false), true);
  EXPECT_GT(a.summary.value("gains_updates", 0), 0);
  int both = 0;
  for (const auto& [key, cost] : a.gains_cost) both += key.second == 1 && a.gains_cost.count({key.first, 0});
  EXPECT_GE(both, 10) << "periods with messages of both instances";
  expect_identical_to_harness(a, sets);
}

// Migration (DESIGN.md section 3): instance 1 starts every solve without the feasible seed, so
// its own period-0 solve stays infeasible; from period 1 on it has instance 0's period-0
// solution among its starts, and its published cost drops to instance 0's.
TEST(ClosedLoop, AnIslandFromAPoorStartAdoptsTheOthersBestWithinTwoPeriods) {
  const auto dir = ut::fresh_dir("migration-scenario");
  std::string text = ut::read_file(ut::source_dir() / "deploy/scenarios/grasp.yaml");
  text = text.substr(0, text.find("\nprocesses:"));
  text += "\nprocesses:\n"
          "  - {name: recorder, command: uvms-recorder}\n"
          "  - {name: plant, command: uvms-plant, ends_run: true}\n"
          "  - {name: observer, command: uvms-observer}\n"
          "  - {name: controller, command: uvms-controller}\n"
          "  - {name: optimizer, command: uvms-optimizer, args: [--set, optimizer.instance=0]}\n"
          "  - {name: optimizer-poor, command: uvms-optimizer,\n"
          "     args: [--set, optimizer.instance=1, --set, optimizer.seed_start=false]}\n";
  const fs::path file = dir / "migration.yaml";
  std::ofstream(file) << text;
  const std::vector<std::string> sets{
      // direct: a random start in the paper's 84-number space is infeasible (in the structured
      // space every candidate is LMI-feasible by construction).
      "duration_s=0.6", "optimizer.instances=2", "optimizer.max_evals=3000",
      "optimizer.parametrization=direct",
      "model.params_file=" + (ut::source_dir() / "model/uvms_params.yaml").string(),
      "dds.profiles_file=" + ut::profiles_file().string()};
  const Recording r = run_dds(sets, "migration", file);
  ASSERT_EQ(r.compose_exit, 0);
  auto cost = [&](std::uint64_t period, std::uint32_t instance) {
    const auto it = r.gains_cost.find({period, instance});
    return it == r.gains_cost.end() ? std::nan("") : it->second;
  };
  std::printf("[ figures  ] cost by period (instance 0 / poor instance 1):");
  for (std::uint64_t n = 0; n < 4; ++n) std::printf("  %llu: %.6g / %.6g", static_cast<unsigned long long>(n), cost(n, 0), cost(n, 1));
  std::printf("\n");
  auto feasible = [&](std::uint64_t period, std::uint32_t instance) {
    const auto it = r.gains_feasible.find({period, instance});
    return it != r.gains_feasible.end() && it->second;
  };
  EXPECT_TRUE(feasible(0, 0)) << "instance 0 is seeded: feasible";
  EXPECT_FALSE(feasible(0, 1)) << "the poor start should be infeasible at period 0";
  EXPECT_GT(cost(0, 1), cost(0, 0));
  // Within two periods the poor island's published cost is the other's (it adopted it).
  const bool adopted = cost(1, 1) <= cost(1, 0) * (1 + 1e-9) || cost(2, 1) <= cost(2, 0) * (1 + 1e-9);
  EXPECT_TRUE(adopted) << "period 1: " << cost(1, 1) << " vs " << cost(1, 0) << ", period 2: "
                       << cost(2, 1) << " vs " << cost(2, 0);
}

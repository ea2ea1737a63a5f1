// Fleets (DESIGN.md section 10.6): `vehicles: 4` starts plant, observer and controller per
// vehicle and one optimiser pool for all. In lockstep each vehicle's figures must be those of
// that vehicle run alone (same seed, same vehicle id), to the last bit: without optimiser,
// with a pool of one instance solving for every vehicle, and with a pool of two.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "config/metrics.hpp"
#include "tests/support/compose_args.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace ut = uvms::testing;

namespace {

nlohmann::json run(const fs::path& out, int domain, const std::vector<std::string>& sets) {
  std::vector<std::string> all{"duration_s=2", "recorder.plots=false",
                               "dds.vendor=" + ut::test_vendor_name()};
  all.insert(all.end(), sets.begin(), sets.end());
  const auto argv = ut::grasp_up_args(out, domain, 300, all);
  const fs::path log = out.string() + ".log";
  ut::ChildProcess c(argv, log);
  const auto st = c.wait(400s);
  EXPECT_TRUE(st && WIFEXITED(*st) && WEXITSTATUS(*st) == 0) << ut::read_file(log);
  return uvms::config::read_json_file(out / "summary.json");
}

// The simulated figures of one vehicle (deploy/compare_runs.py's list).
const char* const kSimulated[] = {"steps",           "ee_error_rms_m",     "ee_error_final_m",
                                  "ee_error_max_m",  "tau_max_abs",        "saturated_steps",
                                  "hinf_torque_share", "degraded_steps",   "gains_updates",
                                  "estimate_error_rms"};

void expect_each_vehicle_as_alone(const std::string& tag, const std::vector<std::string>& sets) {
  ut::DomainLease lease;
  const fs::path dir = ut::fresh_dir(tag);
  std::vector<std::string> fleet_sets = sets;
  fleet_sets.push_back("vehicles=4");
  const auto fleet = run(dir / "fleet", lease.domain(), fleet_sets);
  ASSERT_EQ(fleet["outcome"], "completed");
  EXPECT_TRUE(fleet["deterministic"].get<bool>());
  // Nothing lost inside the recording. Not the recording check: on this 2-core machine the
  // recorder (sched other) falls behind the 12 SCHED_FIFO nodes of 4 vehicles, and their
  // writers stop 2 s after the run, before it has heard their last few hundred samples (README,
  // "Fleets"). One vehicle (multihost_test, recording_test) is recorded completely.
  EXPECT_EQ(fleet["recorder"]["lost"], 0) << fleet["recorder"];
  // The five 1 kHz streams of 4 vehicles, 2000 steps: at least 90 % of them.
  EXPECT_GT(fleet["recorder"]["rows"].get<double>(), 0.9 * 5 * 4 * 2000) << fleet["recorder"];
  ASSERT_EQ(fleet["vehicles"].size(), 4u);
  EXPECT_EQ(fleet["fleet"]["vehicles"], 4);
  EXPECT_EQ(fleet["fleet"]["steps"], 4 * fleet["vehicles"][0]["steps"].get<int>());
  for (int v = 0; v < 4; ++v) {
    std::vector<std::string> alone_sets = sets;
    alone_sets.push_back("vehicle=" + std::to_string(v));
    const auto alone = run(dir / ("alone" + std::to_string(v)), lease.domain(), alone_sets);
    const auto& mine = fleet["vehicles"][v];
    EXPECT_EQ(mine["vehicle"], v);
    for (const char* k : kSimulated) EXPECT_EQ(mine[k], alone[k]) << "vehicle " << v << ": " << k;
    if (v > 0) {  // each vehicle its own draws and task, not vehicle 0's again
      EXPECT_NE(mine["ee_error_rms_m"], fleet["vehicles"][0]["ee_error_rms_m"]) << v;
    }
  }
  // Vehicle 0 stays at the top level, as without a fleet.
  for (const char* k : kSimulated) EXPECT_EQ(fleet[k], fleet["vehicles"][0][k]) << k;
}

}  // namespace

TEST(Fleet, FourVehiclesWithoutOptimiserEachAsItsRunAlone) {
  expect_each_vehicle_as_alone("fleet_none", {"optimizer.instances=0"});
}

TEST(Fleet, FourVehiclesWithAPoolOfOneEachAsItsRunAlone) {
  expect_each_vehicle_as_alone("fleet_pool1", {"optimizer.instances=1"});
}

// A pool of two for four vehicles: instance j solves for vehicles j and j + 2, each vehicle
// gets its gains every period, and the run stays deterministic.
TEST(Fleet, APoolOfTwoSplitsTheVehiclesAndEveryVehicleGetsItsGains) {
  ut::DomainLease lease;
  const fs::path dir = ut::fresh_dir("fleet_pool2");
  const auto fleet = run(dir / "fleet", lease.domain(), {"vehicles=4", "optimizer.instances=2"});
  ASSERT_EQ(fleet["outcome"], "completed");
  EXPECT_TRUE(fleet["deterministic"].get<bool>());
  EXPECT_EQ(fleet["fleet"]["degraded_steps"], 0);
  const auto& a = fleet["nodes"]["optimizer"]["optimizer"]["vehicles"];
  const auto& b = fleet["nodes"]["optimizer-1"]["optimizer"]["vehicles"];
  EXPECT_EQ(a.size(), 2u) << a;
  EXPECT_TRUE(a.contains("0") && a.contains("2")) << a;
  EXPECT_TRUE(b.contains("1") && b.contains("3")) << b;
  for (int v = 0; v < 4; ++v) {
    EXPECT_GT(fleet["vehicles"][v]["gains_updates"].get<int>(), 0) << v;
  }
}

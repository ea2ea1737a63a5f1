// The in-process harness on the grasp scenario: the closed loop of every law.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "config/loader.hpp"
#include "sim/simulation.hpp"
#include "tests/support/test_support.hpp"

namespace {

uvms::config::Scenario grasp(const std::vector<std::string>& sets = {}) {
  return uvms::config::load_scenario(uvms::testing::source_dir() / "deploy/scenarios/grasp.yaml",
                                     sets);
}

}  // namespace

// Each term of eq. 17 must earn its place on the grasp with the default gains (no optimiser):
// the NDO (proposed against ctc_hinf, ctc_ndo against ctc) and the H-infinity term (ctc_hinf
// against ctc, proposed against ctc_ndo) each cut the ee RMS error by a factor; the law's own
// command stays inside eq. 39 but for a few steps (saturated_steps counts the unclamped
// command, which the plant's tau_limit_violations cannot see: the law clamps).
TEST(Simulation, TheNdoAndTheHinfTermEachCutTheErrorWithinTheLimits) {
  std::map<std::string, uvms::sim::RunSummary> r;
  for (const char* law : {"proposed", "ctc_ndo", "ctc_hinf", "ctc"}) {
    uvms::sim::Simulation sim(grasp({"optimizer.instances=0", std::string("controller.law=") + law}));
    sim.run();
    r[law] = sim.summary();
    EXPECT_EQ(r[law].steps, 30000u);
    EXPECT_EQ(r[law].invalid_commands, 0u);
    EXPECT_LE(r[law].saturated_steps, 5u) << law;
    std::printf("%-9s ee rms %.4g m, final %.4g m, max %.4g m, saturated steps %llu, "
                "hinf share p50 %.3f\n",
                law, r[law].ee_error_rms_m, r[law].ee_error_final_m, r[law].ee_error_max_m,
                static_cast<unsigned long long>(r[law].saturated_steps), r[law].hinf_share_p50);
  }
  EXPECT_LT(r["proposed"].ee_error_final_m, 0.01);
  EXPECT_LT(r["ctc_hinf"].ee_error_rms_m, 0.6 * r["ctc"].ee_error_rms_m);
  EXPECT_LT(r["proposed"].ee_error_rms_m, 0.6 * r["ctc_ndo"].ee_error_rms_m);
  EXPECT_LT(r["ctc_ndo"].ee_error_rms_m, 0.2 * r["ctc"].ee_error_rms_m);
  EXPECT_LT(r["proposed"].ee_error_rms_m, 0.2 * r["ctc_hinf"].ee_error_rms_m);
  // The H-infinity term is a substantial share of the feedback; the u = 0 laws have none.
  EXPECT_GE(r["proposed"].hinf_share_p50, 0.2);
  EXPECT_GE(r["ctc_hinf"].hinf_share_p50, 0.2);
  EXPECT_EQ(r["ctc"].hinf_share_max, 0.0);
  EXPECT_EQ(r["ctc_ndo"].hinf_share_max, 0.0);
}

TEST(Simulation, EveryLawCompletesTheScenario) {
  for (const char* law : {"ctc_ndo", "ctc_hinf", "ctc", "smc", "pid", "hinf_kleinman"}) {
    uvms::sim::Simulation sim(grasp({std::string("controller.law=") + law}));
    sim.run();
    const auto r = sim.summary();
    EXPECT_EQ(r.steps, 30000u) << law;
    EXPECT_EQ(r.tau_limit_violations, 0u) << law;
    EXPECT_TRUE(std::isfinite(r.ee_error_rms_m)) << law;
    std::printf("%-14s ee rms %.4g m, final %.4g m, max %.4g m, saturated steps %llu\n", law,
                r.ee_error_rms_m, r.ee_error_final_m, r.ee_error_max_m,
                static_cast<unsigned long long>(r.saturated_steps));
  }
}

TEST(Simulation, SameScenarioSameSeedIsBitIdentical) {
  auto s = grasp({"duration_s=2"});
  uvms::sim::Simulation a(s), b(s);
  while (!a.done()) {
    const auto& va = a.step();
    const auto& vb = b.step();
    ASSERT_EQ(va.state->q, vb.state->q) << "k = " << va.k;
    ASSERT_EQ(va.command->tau_body, vb.command->tau_body) << "k = " << va.k;
  }
}

TEST(Simulation, TheObserverFollowsTheLumpedDisturbance) {
  // Estimate error against the lumped disturbance, relative to the disturbance itself.
  uvms::sim::Simulation sim(grasp());
  double err = 0, ref = 0;
  sim.run([&](const uvms::sim::StepView& v) {
    if (v.k < 1000) return;  // after the observer's first second
    err += (*v.estimate - v.truth->tau_lumped).squaredNorm();
    ref += v.truth->tau_lumped.squaredNorm();
  });
  EXPECT_LT(std::sqrt(err / ref), 0.1);
}

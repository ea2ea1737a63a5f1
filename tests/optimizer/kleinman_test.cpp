// The structured algorithms and the solver on real snapshots of the grasp scenario.
#include <gtest/gtest.h>

#include <chrono>

#include "config/loader.hpp"
#include "controller/riccati.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "optimizer/kleinman.hpp"
#include "optimizer/solver.hpp"
#include "sim/simulation.hpp"
#include "tests/optimizer/snapshot_support.hpp"
#include "tests/support/test_support.hpp"

namespace {

using uvms::testing::grasp;
using uvms::testing::harness_snapshot;

using uvms::opt::Snapshot;

struct Fixture {
  uvms::config::Scenario s = grasp();
  uvms::model::ModelParams truth = uvms::model::load_model_params(s);
  uvms::model::Model nominal{uvms::model::nominal_params(truth, s)};
};

}  // namespace

TEST(Kleinman, KeepsTheDefaultCtcGainsAndReachesGammaStarOfThem) {
  for (const char* space : {"structured", "direct"}) {
    const auto s = grasp({std::string("optimizer.parametrization=") + space});
    const auto truth = uvms::model::load_model_params(s);
    const uvms::model::Model nominal{uvms::model::nominal_params(truth, s)};
    uvms::opt::GainsSolver solver(nominal, s, 0, uvms::config::OptAlgorithm::kKleinman);
    const auto sol = solver.solve(harness_snapshot(s, 0), 0);
    ASSERT_TRUE(sol.eval.feasible) << space;
    const double gs = uvms::control::gamma_star(225, 30, {.c_e = 1000, .c_de = 1, .rho = 1});
    for (int i = 0; i < 12; ++i) {
      EXPECT_DOUBLE_EQ(sol.gains.p(i), 225);
      EXPECT_DOUBLE_EQ(sol.gains.v(i), 30);
    }
    EXPECT_GT(sol.gains.gamma, gs);
    // Nothing binds at the start: the bisection goes down from the seed's 1.05 gamma*.
    EXPECT_LT(sol.gains.gamma, 1.01 * gs) << space;
    EXPECT_LT(sol.eval.cost, sol.gains.seed_cost) << space;
    EXPECT_LE(sol.evals, 100u);
  }
}

// In the structured space every algorithm must move: the seed (s = 1.05 at the default p, v)
// is far from the optimum, so an algorithm that only evaluated its starts would fail the
// 1 % improvement; none may beat reference, and wolf_pack (the paper's) must be within 2 % of it.
TEST(Solver, EveryAlgorithmImprovesOnTheSeedAndNoneBeatsReference) {
  Fixture f;
  const Snapshot snap = harness_snapshot(f.s, 5500);  // after the first disturbance step
  double ref_cost = 0;
  {
    uvms::opt::GainsSolver r(f.nominal, f.s, 0, uvms::config::OptAlgorithm::kReference);
    ref_cost = r.solve(snap, 0, {}, 20000).eval.cost;
  }
  for (auto a : {uvms::config::OptAlgorithm::kWolfPack, uvms::config::OptAlgorithm::kGwo,
                 uvms::config::OptAlgorithm::kPso, uvms::config::OptAlgorithm::kGa,
                 uvms::config::OptAlgorithm::kAco, uvms::config::OptAlgorithm::kKleinman}) {
    uvms::opt::GainsSolver solver(f.nominal, f.s, 0, a);
    const auto t0 = std::chrono::steady_clock::now();
    const auto sol = solver.solve(snap, 0, {}, 20000);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double seed_cost = sol.gains.seed_cost;
    EXPECT_TRUE(sol.eval.feasible) << solver.algorithm().name();
    EXPECT_LT(sol.eval.cost, 0.99 * seed_cost) << solver.algorithm().name();
    EXPECT_LE(sol.evals, 20000u);
    EXPECT_GE(sol.eval.cost, ref_cost * (1 - 1e-9)) << solver.algorithm().name()
                                                    << " beat reference";
    if (a == uvms::config::OptAlgorithm::kWolfPack) {
      EXPECT_LT(sol.eval.cost, 1.02 * ref_cost);
    }
    std::printf("%-10s cost %.6g (seed %.6g, reference %.6g, ratio %.4f) evals %llu, %.1f ms\n",
                solver.algorithm().name().c_str(), sol.eval.cost, seed_cost, ref_cost,
                sol.eval.cost / ref_cost, static_cast<unsigned long long>(sol.evals), ms);
  }
}

// Every algorithm also takes the paper's direct 84-number space: a point of the right length,
// feasible (the seed is among the starts), within the budget, never below reference.
TEST(Solver, EveryAlgorithmWorksInTheDirectSpaceToo) {
  const auto s = grasp({"optimizer.parametrization=direct"});
  const auto truth = uvms::model::load_model_params(s);
  const uvms::model::Model nominal{uvms::model::nominal_params(truth, s)};
  const Snapshot snap = harness_snapshot(s, 5500);
  uvms::opt::GainsSolver r(nominal, s, 0, uvms::config::OptAlgorithm::kReference);
  const double ref_cost = r.solve(snap, 0, {}, 3000).eval.cost;
  for (auto a : {uvms::config::OptAlgorithm::kWolfPack, uvms::config::OptAlgorithm::kGwo,
                 uvms::config::OptAlgorithm::kPso, uvms::config::OptAlgorithm::kGa,
                 uvms::config::OptAlgorithm::kAco, uvms::config::OptAlgorithm::kKleinman}) {
    uvms::opt::GainsSolver solver(nominal, s, 0, a);
    const auto sol = solver.solve(snap, 0, {}, 3000);
    EXPECT_EQ(sol.x.size(), static_cast<std::size_t>(uvms::opt::kDim)) << solver.algorithm().name();
    EXPECT_TRUE(sol.eval.feasible) << solver.algorithm().name();
    EXPECT_LE(sol.evals, 3000u);
    EXPECT_LE(sol.eval.cost, sol.gains.seed_cost) << solver.algorithm().name();
    EXPECT_GE(sol.eval.cost, ref_cost * (1 - 1e-9)) << solver.algorithm().name();
  }
}

TEST(Solver, SameSeedSameSolutionAndWarmStartNeverWorse) {
  Fixture f;
  const Snapshot snap = harness_snapshot(f.s, 2000);
  uvms::opt::GainsSolver a(f.nominal, f.s, 0), b(f.nominal, f.s, 0);
  const auto sa = a.solve(snap, 3, {}, 5000);
  const auto sb = b.solve(snap, 3, {}, 5000);
  EXPECT_EQ(sa.x, sb.x);
  EXPECT_EQ(sa.eval.cost, sb.eval.cost);
  // The next period from the same snapshot starts at the last solution: never worse.
  const auto sa2 = a.solve(snap, 4, {}, 5000);
  EXPECT_LE(sa2.eval.cost, sa.eval.cost);
  // Another instance or period draws another seed.
  EXPECT_NE(uvms::opt::solve_seed(1, 0, 3), uvms::opt::solve_seed(1, 1, 3));
  EXPECT_NE(uvms::opt::solve_seed(1, 0, 3), uvms::opt::solve_seed(1, 0, 4));
}

// The Wolf Pack Algorithm: the pinned derived quantities, convergence on sphere and Rastrigin
// within stated budgets, determinism, the exact budget, warm starts and parameter validation.

#include "optimizer/wolf_pack.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/malloc_counter.hpp"

namespace uvms::opt {
namespace {

Bounds cube(std::size_t dim, double half) {
  return {std::vector<double>(dim, -half), std::vector<double>(dim, half)};
}

// Sphere sum x^2, counting its calls.
struct Sphere {
  std::size_t dim;
  std::uint64_t* calls;
  double operator()(const double* x) const {
    ++*calls;
    double s = 0;
    for (std::size_t d = 0; d < dim; ++d) s += x[d] * x[d];
    return s;
  }
};

double rastrigin(const double* x, std::size_t dim) {
  double s = 10.0 * static_cast<double>(dim);
  for (std::size_t d = 0; d < dim; ++d) {
    s += x[d] * x[d] - 10.0 * std::cos(2.0 * std::numbers::pi * x[d]);
  }
  return s;
}

// First evaluation count at which the trace reaches `level` (0 if never).
std::uint64_t evals_to_reach(const SolveResult& r, double level) {
  for (const auto& p : r.trace) {
    if (p.best <= level) return p.evals;
  }
  return 0;
}

TEST(WolfPackDerive, PinsTable4QuantitiesOnUnequalRanges) {
  const Bounds box{{-1.0, 0.0, -10.0}, {1.0, 5.0, 30.0}};  // ranges 2, 5, 40
  const WolfPackDerived d = derive(WolfPackParams{}, box);
  EXPECT_EQ(d.n_searching, 140u);  // round(0.7 * 200)
  EXPECT_EQ(d.n_encircling, 59u);  // 200 - 140 - 1
  EXPECT_EQ(d.n_renewed, 30u);     // round(0.5 * 59)
  const std::vector<double> range{2.0, 5.0, 40.0};
  ASSERT_EQ(d.step_a.size(), 3u);
  ASSERT_EQ(d.step_b.size(), 3u);
  ASSERT_EQ(d.step_c.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(d.step_a[k], 0.01 * range[k]) << k;
    EXPECT_DOUBLE_EQ(d.step_b[k], 2.0 * d.step_a[k]) << k;
    EXPECT_DOUBLE_EQ(d.step_c[k], 0.5 * d.step_a[k]) << k;
  }
  EXPECT_DOUBLE_EQ(d.d_near, (2.0 + 5.0 + 40.0) / (3.0 * 50.0));  // eq. 34
}

TEST(WolfPackDerive, DistanceIsMeanAbsoluteDifference) {
  const double a[] = {1.0, 2.0, 3.0, -4.0};
  const double b[] = {2.0, 0.0, 3.0, 4.0};
  EXPECT_DOUBLE_EQ(wolf_distance(a, b, 4), (1.0 + 2.0 + 0.0 + 8.0) / 4.0);
  EXPECT_DOUBLE_EQ(wolf_distance(a, a, 4), 0.0);
}

TEST(WolfPack, OneIterationOnAFlatCostUsesThePinnedCounts) {
  // Nothing ever improves on a flat cost, so every phase runs to its limit: 200 initial wolves,
  // 140 searching wolves x 98 trials (t = 50 and t = 100 give sin = 0 and are skipped), 59
  // encircling wolves x 10 running steps (a random wolf is ~3.4 from the leader, far beyond
  // d_near = 0.2048, and 10 steps of 0.2048 cannot close that), 59 x 20 besieging steps and 30
  // renewed wolves.
  std::uint64_t calls = 0;
  const CostFunction flat = [&calls](const double*) {
    ++calls;
    return 1.0;
  };
  WolfPackParams one;
  one.num_max = 1;
  SolveOptions opt;
  opt.max_evals = 1'000'000;
  const SolveResult r = WolfPack(one).solve(flat, cube(30, 5.12), opt);
  EXPECT_EQ(r.evals, 200u + 140u * 98u + 59u * 10u + 59u * 20u + 30u);
  EXPECT_EQ(r.evals, calls);
  EXPECT_EQ(r.iterations, 1u);
}

TEST(WolfPack, Sphere30DReaches1em6WithinTable4Budget) {
  // Table 4: 100 iterations of ~15,000 evaluations each; the stated budget is 1.6 million.
  constexpr std::uint64_t kBudget = 1'600'000;
  std::uint64_t calls = 0;
  const Sphere sphere{30, &calls};
  SolveOptions opt;
  opt.max_evals = kBudget;
  opt.seed = 7;
  opt.trace = true;
  const SolveResult r = WolfPack().solve(sphere, cube(30, 5.12), opt);
  std::cout << "[wolf_pack sphere-30] best " << r.cost << " after " << r.evals
            << " evaluations; <= 1e-6 first at " << evals_to_reach(r, 1e-6) << "\n";
  EXPECT_LE(r.cost, 1e-6);
  EXPECT_LE(r.evals, kBudget);
  EXPECT_EQ(r.evals, calls);
  EXPECT_EQ(r.iterations, 100u);
}

TEST(WolfPack, Rastrigin10DReaches5WithinBudget) {
  constexpr std::uint64_t kBudget = 300'000;  // 20 iterations
  const CostFunction f = [](const double* x) { return rastrigin(x, 10); };
  SolveOptions opt;
  opt.max_evals = kBudget;
  opt.seed = 3;
  opt.trace = true;
  const SolveResult r = WolfPack().solve(f, cube(10, 5.12), opt);
  std::cout << "[wolf_pack rastrigin-10] best " << r.cost << " after " << r.evals
            << " evaluations; <= 5 first at " << evals_to_reach(r, 5.0) << "\n";
  EXPECT_LE(r.cost, 5.0);
  EXPECT_LE(r.evals, kBudget);
  EXPECT_NEAR(r.cost, rastrigin(r.x.data(), 10), 0.0);  // the reported cost is the point's
}

TEST(WolfPack, SameSeedIsBitIdenticalAndAnotherSeedDiffers) {
  const CostFunction f = [](const double* x) { return rastrigin(x, 10); };
  SolveOptions opt;
  opt.max_evals = 40'000;
  opt.seed = 11;
  opt.starts = {std::vector<double>(10, 1.5)};
  const WolfPack wp;
  const SolveResult a = wp.solve(f, cube(10, 5.12), opt);
  const SolveResult b = wp.solve(f, cube(10, 5.12), opt);
  EXPECT_EQ(a.x, b.x);  // exact comparison of doubles: bit-identical
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.evals, b.evals);
  EXPECT_EQ(a.iterations, b.iterations);
  opt.seed = 12;
  const SolveResult c = wp.solve(f, cube(10, 5.12), opt);
  EXPECT_NE(a.x, c.x);
}

TEST(WolfPack, BudgetIsNeverExceededAndEvalsEqualCalls) {
  const WolfPack wp;
  // Below the pack size, inside the first iteration, mid-phase and a full run's worth.
  for (const std::uint64_t budget : {1ull, 150ull, 200ull, 201ull, 7'777ull, 123'457ull}) {
    std::uint64_t calls = 0;
    const Sphere sphere{5, &calls};
    SolveOptions opt;
    opt.max_evals = budget;
    opt.seed = budget;
    const SolveResult r = wp.solve(sphere, cube(5, 5.12), opt);
    EXPECT_EQ(r.evals, calls) << budget;
    EXPECT_EQ(r.evals, budget) << budget;  // none of these runs can finish 100 iterations early
    EXPECT_EQ(r.x.size(), 5u);
    EXPECT_TRUE(std::isfinite(r.cost));
  }
  // A full run stops at num_max iterations, below a larger budget.
  std::uint64_t calls = 0;
  WolfPackParams small;
  small.num_max = 3;
  SolveOptions opt;
  opt.max_evals = 10'000'000;
  const SolveResult r = WolfPack(small).solve(Sphere{5, &calls}, cube(5, 5.12), opt);
  EXPECT_EQ(r.iterations, 3u);
  EXPECT_EQ(r.evals, calls);
  EXPECT_LT(r.evals, 3u * 16'000u);
}

TEST(WolfPack, ZeroBudgetEvaluatesNothing) {
  std::uint64_t calls = 0;
  SolveOptions opt;
  opt.max_evals = 0;
  opt.starts = {{1.0, 2.0}};
  const SolveResult r = WolfPack().solve(Sphere{2, &calls}, cube(2, 5.12), opt);
  EXPECT_EQ(calls, 0u);
  EXPECT_EQ(r.evals, 0u);
  EXPECT_EQ(r.x, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(r.cost, std::numeric_limits<double>::infinity());
}

TEST(WolfPack, StartAtTheOptimumIsKept) {
  std::uint64_t calls = 0;
  SolveOptions opt;
  opt.max_evals = 20'000;
  opt.starts = {std::vector<double>(8, 3.0), std::vector<double>(8, 0.0)};
  const SolveResult r = WolfPack().solve(Sphere{8, &calls}, cube(8, 5.12), opt);
  EXPECT_EQ(r.cost, 0.0);
  EXPECT_EQ(r.x, std::vector<double>(8, 0.0));
}

TEST(WolfPack, ResultIsAtLeastAsGoodAsTheBestStart) {
  std::uint64_t calls = 0;
  const Sphere sphere{8, &calls};
  const std::vector<double> start(8, 0.01);
  SolveOptions opt;
  opt.max_evals = 250;  // the initial pack plus 50 scouting trials: no time to converge
  opt.starts = {start};
  const SolveResult r = WolfPack().solve(sphere, cube(8, 5.12), opt);
  EXPECT_LE(r.cost, sphere(start.data()));
}

TEST(WolfPack, TargetStopsEarlyAndTraceIsMonotone) {
  std::uint64_t calls = 0;
  SolveOptions opt;
  opt.max_evals = 1'000'000;
  opt.target = 1.0;
  opt.trace = true;
  const SolveResult r = WolfPack().solve(Sphere{10, &calls}, cube(10, 5.12), opt);
  EXPECT_LE(r.cost, 1.0);
  EXPECT_LT(r.evals, opt.max_evals);
  EXPECT_EQ(r.evals, calls);
  ASSERT_GE(r.trace.size(), 2u);
  for (std::size_t k = 1; k < r.trace.size(); ++k) {
    EXPECT_LE(r.trace[k].best, r.trace[k - 1].best);
    EXPECT_GE(r.trace[k].evals, r.trace[k - 1].evals);
  }
  EXPECT_EQ(r.trace.back().evals, r.evals);
  EXPECT_EQ(r.trace.back().best, r.cost);
  // The improving point that stopped the run is the last strict improvement.
  EXPECT_LE(r.trace[r.trace.size() - 2].best, 1.0);
}

TEST(WolfPack, AllocationsDoNotGrowWithTheBudget) {
#if UVMS_TEST_COUNT_MALLOC
  const WolfPack wp;
  auto allocs_for = [&](std::uint64_t budget) {
    std::uint64_t calls = 0;
    const CostFunction f = Sphere{6, &calls};
    const Bounds box = cube(6, 5.12);
    SolveOptions opt;
    opt.max_evals = budget;
    g_allocs = 0;
    g_count_allocs = true;
    const SolveResult r = wp.solve(f, box, opt);
    g_count_allocs = false;
    EXPECT_EQ(r.evals, budget);
    return g_allocs.load();
  };
  EXPECT_EQ(allocs_for(5'000), allocs_for(100'000));
#else
  GTEST_SKIP() << "allocation counting needs the glibc interposer";
#endif
}

TEST(WolfPack, RejectsOutOfRangeParameters) {
  auto throws_with = [](WolfPackParams p, const std::string& word) {
    try {
      WolfPack{p};
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
      return;
    }
    ADD_FAILURE() << "no throw for " << word;
  };
  WolfPackParams p;
  p.alpha = 1.2;
  throws_with(p, "alpha");
  p = {};
  p.n = 2;
  throws_with(p, "n (wolves)");
  p = {};
  p.omega = 0;
  throws_with(p, "omega");
  p = {};
  p.s = -0.01;
  throws_with(p, "s (step");
  p = {};
  p.beta = 1.5;
  throws_with(p, "beta");
  p = {};
  p.t_max = 0;
  throws_with(p, "t_max");
  p = {};
  p.num_max = 0;
  throws_with(p, "num_max");
  p = {};
  p.n = 4;
  p.alpha = 0.9;  // round(3.6) = 4 searching wolves leave none to encircle
  throws_with(p, "alpha * n");
  EXPECT_NO_THROW(WolfPack{WolfPackParams{}});
  // Bad bounds are rejected by solve.
  std::uint64_t calls = 0;
  EXPECT_THROW(WolfPack().solve(Sphere{2, &calls}, Bounds{{0.0, 1.0}, {1.0, 1.0}}, {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace uvms::opt

// The pagmo adapters: each solves the 30-D sphere within a stated budget, never exceeds the
// budget, is deterministic per seed, keeps warm starts, and the factory rejects unknown names.

#include "optimizer/pagmo_algorithms.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace uvms::opt {
namespace {

Bounds cube(std::size_t dim, double half) {
  return {std::vector<double>(dim, -half), std::vector<double>(dim, half)};
}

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

std::uint64_t evals_to_reach(const SolveResult& r, double level) {
  for (const auto& p : r.trace) {
    if (p.best <= level) return p.evals;
  }
  return 0;
}

struct SphereCase {
  const char* name;
  std::size_t pop;  // 0 = the adapter's default
  std::uint64_t budget;
};

// Budgets are about twice the evaluations measured to reach 1e-3 (pagmo 2.18, seed 1..5).
const SphereCase kSphereCases[] = {
    {"gwo", 0, 5'000},     // reaches 1e-3 after ~1,900 evaluations (pop 50)
    {"pso", 0, 40'000},    // ~21,000 (pop 50)
    {"ga", 0, 150'000},    // ~55,000-85,000 (pop 50): the GA needs the largest budget
    {"aco", 0, 20'000},    // ~10,000 (pop 50, kernel 50)
    {"cmaes", 0, 10'000},  // ~2,300 (pop 14); stops on pagmo's ftol/xtol at ~3,500
};

class PagmoSphere : public ::testing::TestWithParam<SphereCase> {};

TEST_P(PagmoSphere, Sphere30DReaches1em3WithinBudget) {
  const SphereCase c = GetParam();
  std::uint64_t calls = 0;
  SolveOptions opt;
  opt.max_evals = c.budget;
  opt.seed = 1;
  opt.trace = true;
  const auto algo = make_pagmo_algorithm(c.name, {c.pop});
  EXPECT_EQ(algo->name(), c.name);
  const SolveResult r = algo->solve(Sphere{30, &calls}, cube(30, 5.12), opt);
  std::cout << "[" << c.name << " sphere-30] best " << r.cost << " after " << r.evals
            << " evaluations; <= 1e-3 first at " << evals_to_reach(r, 1e-3) << "\n";
  EXPECT_LE(r.cost, 1e-3);
  EXPECT_LE(r.evals, c.budget);
  EXPECT_EQ(r.evals, calls);
  ASSERT_EQ(r.x.size(), 30u);
  std::uint64_t check = 0;
  const Sphere recompute{30, &check};
  EXPECT_EQ(r.cost, recompute(r.x.data()));  // the reported cost is the point's
}

TEST_P(PagmoSphere, BudgetIsExactAndSameSeedIsIdentical) {
  const SphereCase c = GetParam();
  const auto algo = make_pagmo_algorithm(c.name, {c.pop});
  // Below the population, one odd evaluation past a generation, and an odd mid-run budget.
  for (const std::uint64_t budget : {7ull, 51ull, 1'237ull}) {
    std::uint64_t calls = 0;
    SolveOptions opt;
    opt.max_evals = budget;
    opt.seed = 5;
    const SolveResult a = algo->solve(Sphere{10, &calls}, cube(10, 5.12), opt);
    EXPECT_LE(a.evals, budget) << c.name << " " << budget;
    EXPECT_EQ(a.evals, calls) << c.name << " " << budget;
    EXPECT_TRUE(std::isfinite(a.cost));
    const SolveResult b = algo->solve(Sphere{10, &calls}, cube(10, 5.12), opt);
    EXPECT_EQ(a.x, b.x) << c.name << " " << budget;
    EXPECT_EQ(a.cost, b.cost) << c.name << " " << budget;
    EXPECT_EQ(a.evals, b.evals) << c.name << " " << budget;
  }
  // Below the population the budget is used to the last evaluation.
  std::uint64_t calls = 0;
  SolveOptions opt;
  opt.max_evals = 3;
  EXPECT_EQ(algo->solve(Sphere{10, &calls}, cube(10, 5.12), opt).evals, 3u);
  EXPECT_EQ(calls, 3u);
}

TEST_P(PagmoSphere, AnotherSeedDiffers) {
  const SphereCase c = GetParam();
  const auto algo = make_pagmo_algorithm(c.name, {c.pop});
  std::uint64_t calls = 0;
  SolveOptions opt;
  opt.max_evals = 600;
  opt.seed = 1;
  const SolveResult a = algo->solve(Sphere{10, &calls}, cube(10, 5.12), opt);
  opt.seed = 2;
  const SolveResult b = algo->solve(Sphere{10, &calls}, cube(10, 5.12), opt);
  EXPECT_NE(a.x, b.x) << c.name;
}

TEST_P(PagmoSphere, WarmStartAtTheOptimumIsKept) {
  const SphereCase c = GetParam();
  const auto algo = make_pagmo_algorithm(c.name, {c.pop});
  std::uint64_t calls = 0;
  SolveOptions opt;
  opt.max_evals = 500;
  opt.starts = {std::vector<double>(10, 2.0), std::vector<double>(10, 0.0)};
  opt.trace = true;
  const SolveResult r = algo->solve(Sphere{10, &calls}, cube(10, 5.12), opt);
  EXPECT_EQ(r.cost, 0.0) << c.name;
  EXPECT_EQ(r.x, std::vector<double>(10, 0.0)) << c.name;
  // The optimum is the second start: the trace reaches 0 at the second evaluation.
  EXPECT_EQ(evals_to_reach(r, 0.0), 2u) << c.name;
}

TEST_P(PagmoSphere, TargetStopsEarly) {
  const SphereCase c = GetParam();
  const auto algo = make_pagmo_algorithm(c.name, {c.pop});
  std::uint64_t calls = 0;
  SolveOptions opt;
  opt.max_evals = c.budget;
  opt.target = 10.0;
  const SolveResult r = algo->solve(Sphere{30, &calls}, cube(30, 5.12), opt);
  EXPECT_LE(r.cost, 10.0) << c.name;
  EXPECT_LT(r.evals, c.budget) << c.name;
  EXPECT_EQ(r.evals, calls) << c.name;
}

INSTANTIATE_TEST_SUITE_P(Adapters, PagmoSphere, ::testing::ValuesIn(kSphereCases),
                         [](const ::testing::TestParamInfo<SphereCase>& param_info) {
                           return std::string(param_info.param.name);
                         });

TEST(PagmoFactory, UnknownNameThrowsListingTheValidNames) {
  try {
    make_pagmo_algorithm("de", {});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'de'"), std::string::npos) << what;
    for (const std::string& name : pagmo_algorithm_names()) {
      EXPECT_NE(what.find(name), std::string::npos) << name << " missing from: " << what;
    }
  }
  EXPECT_EQ(pagmo_algorithm_names(), (std::vector<std::string>{"gwo", "pso", "ga", "aco", "cmaes"}));
}

TEST(PagmoFactory, RejectsTooSmallPopulations) {
  EXPECT_THROW(PagmoAlgorithm("gwo", {2}), std::invalid_argument);
  EXPECT_THROW(PagmoAlgorithm("cmaes", {4}), std::invalid_argument);
  EXPECT_THROW(PagmoAlgorithm("ga", {1}), std::invalid_argument);
  EXPECT_NO_THROW(PagmoAlgorithm("aco", {2}));
  EXPECT_EQ(PagmoAlgorithm("cmaes").pop_size(30), 14u);  // 4 + floor(3 ln 30)
  EXPECT_EQ(PagmoAlgorithm("pso").pop_size(30), 50u);
}

TEST(PagmoFactory, ZeroBudgetEvaluatesNothing) {
  std::uint64_t calls = 0;
  SolveOptions opt;
  opt.max_evals = 0;
  const SolveResult r = PagmoAlgorithm("pso").solve(Sphere{2, &calls}, cube(2, 1.0), opt);
  EXPECT_EQ(calls, 0u);
  EXPECT_EQ(r.evals, 0u);
  EXPECT_EQ(r.x, (std::vector<double>{0.0, 0.0}));
  EXPECT_EQ(r.cost, std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace uvms::opt

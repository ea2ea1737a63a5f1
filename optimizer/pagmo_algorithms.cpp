#include "optimizer/pagmo_algorithms.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>

#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/gaco.hpp>
#include <pagmo/algorithms/gwo.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/threading.hpp>
#include <pagmo/types.hpp>

namespace uvms::opt {
namespace {

constexpr std::size_t kDefaultPop = 50;
constexpr std::size_t kAcoMaxKernel = 63;  // gaco's own default archive size

// Thrown out of fitness() to end an evolution (budget spent or target reached): pagmo has no
// other way to stop an algorithm between two evaluations.
struct StopEvolution {};

// What the pagmo problem shares with solve(): the cost, the budget and the best point seen.
struct Context {
  const CostFunction* cost = nullptr;
  pagmo::vector_double lo, hi;
  std::uint64_t max_evals = 0;
  std::uint64_t evals = 0;
  double target = 0;
  bool stop = false;
  bool trace = false;
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_x;
  std::vector<TracePoint> trace_points;
};

// The pagmo UDP: copies share one Context (pagmo copies the problem into every population).
struct CostProblem {
  std::shared_ptr<Context> ctx;

  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    Context& c = *ctx;
    if (c.stop || c.evals >= c.max_evals) {
      c.stop = true;
      throw StopEvolution{};
    }
    const double f = (*c.cost)(x.data());
    ++c.evals;
    if (f < c.best) {
      c.best = f;
      std::copy(x.begin(), x.end(), c.best_x.begin());
      if (c.trace) c.trace_points.push_back({c.evals, f});
    }
    if (c.best <= c.target) c.stop = true;
    return {f};
  }

  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {ctx->lo, ctx->hi};
  }

  // The cost function keeps mutable workspace: never call it from two threads.
  pagmo::thread_safety get_thread_safety() const { return pagmo::thread_safety::none; }

  std::string get_name() const { return "uvms cost"; }
};

struct NamedKind {
  const char* name;
  PagmoAlgorithm::Kind kind;
};
constexpr NamedKind kKinds[] = {{"gwo", PagmoAlgorithm::Kind::kGwo},
                                {"pso", PagmoAlgorithm::Kind::kPso},
                                {"ga", PagmoAlgorithm::Kind::kGa},
                                {"aco", PagmoAlgorithm::Kind::kAco},
                                {"cmaes", PagmoAlgorithm::Kind::kCmaes}};

std::string valid_names() {
  std::string out;
  for (const auto& k : kKinds) out += (out.empty() ? "" : ", ") + std::string(k.name);
  return out;
}

PagmoAlgorithm::Kind kind_of(std::string_view name) {
  for (const auto& k : kKinds) {
    if (name == k.name) return k.kind;
  }
  throw std::invalid_argument("unknown pagmo algorithm '" + std::string(name) +
                              "'; valid names: " + valid_names());
}

void check_bounds(const Bounds& bounds) {
  if (bounds.lo.size() != bounds.hi.size() || bounds.lo.empty()) {
    throw std::invalid_argument("pagmo algorithm: bounds need lo and hi of the same non-zero length");
  }
  for (std::size_t d = 0; d < bounds.lo.size(); ++d) {
    if (!(bounds.lo[d] < bounds.hi[d]) || !std::isfinite(bounds.lo[d]) ||
        !std::isfinite(bounds.hi[d])) {
      throw std::invalid_argument("pagmo algorithm: bounds need finite lo[d] < hi[d]; dimension " +
                                  std::to_string(d) + " violates it");
    }
  }
}

unsigned to_unsigned(std::uint64_t v) {
  return static_cast<unsigned>(std::min<std::uint64_t>(v, std::numeric_limits<unsigned>::max()));
}

// Runs one evolution of gen generations; StopEvolution ends it early.
pagmo::population evolve(PagmoAlgorithm::Kind kind, unsigned gen, unsigned seed, std::size_t pop,
                         pagmo::population population) {
  switch (kind) {
    case PagmoAlgorithm::Kind::kGwo:
      return pagmo::gwo(gen, seed).evolve(std::move(population));
    case PagmoAlgorithm::Kind::kPso:
      // pagmo's defaults (constriction variant 5, lbest ring of 4).
      return pagmo::pso(gen, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, false, seed)
          .evolve(std::move(population));
    case PagmoAlgorithm::Kind::kGa:
      return pagmo::sga(gen, 0.9, 1.0, 0.02, 1.0, 2u, "exponential", "polynomial", "tournament",
                        seed)
          .evolve(std::move(population));
    case PagmoAlgorithm::Kind::kAco: {
      // gaco needs ker <= population size; threshold 1 is valid for any gen >= 1; acc = 0
      // because the default 0.01 stalls the archive's spread (see the header).
      const auto ker = static_cast<unsigned>(std::min(pop, kAcoMaxKernel));
      return pagmo::gaco(gen, ker, 1.0, 0.0, 0.0, 1u, 7u, 100000u, 100000u, 0.0, false, seed)
          .evolve(std::move(population));
    }
    case PagmoAlgorithm::Kind::kCmaes:
      return pagmo::cmaes(gen, -1, -1, -1, -1, 0.5, 1e-6, 1e-6, false, true, seed)
          .evolve(std::move(population));
  }
  return population;
}

}  // namespace

PagmoAlgorithm::PagmoAlgorithm(std::string_view name, const PagmoParams& params)
    : name_(name), kind_(kind_of(name)), params_(params) {
  const std::size_t p = params.pop_size;
  if (p == 0) return;
  std::size_t min_pop = 2;
  if (kind_ == Kind::kGwo) min_pop = 3;
  if (kind_ == Kind::kCmaes) min_pop = 5;
  if (p < min_pop) {
    throw std::invalid_argument("pagmo algorithm " + name_ + ": pop_size " + std::to_string(p) +
                                " is too small, it needs >= " + std::to_string(min_pop));
  }
}

std::size_t PagmoAlgorithm::pop_size(std::size_t dim) const {
  if (params_.pop_size != 0) return params_.pop_size;
  if (kind_ == Kind::kCmaes) {
    const auto lambda = 4 + static_cast<std::size_t>(3.0 * std::log(static_cast<double>(dim)));
    return std::max<std::size_t>(lambda, 5);
  }
  return kDefaultPop;
}

SolveResult PagmoAlgorithm::solve(const CostFunction& cost, const Bounds& bounds,
                                  const SolveOptions& options) const {
  check_bounds(bounds);
  if (!cost) throw std::invalid_argument("pagmo algorithm: empty cost function");
  const std::size_t dim = bounds.dim();
  for (std::size_t i = 0; i < options.starts.size(); ++i) {
    if (options.starts[i].size() != dim) {
      throw std::invalid_argument("pagmo algorithm: start point " + std::to_string(i) + " has " +
                                  std::to_string(options.starts[i].size()) +
                                  " entries, the bounds have " + std::to_string(dim));
    }
  }
  const std::size_t pop = pop_size(dim);
  const auto seed = static_cast<unsigned>(options.seed ^ (options.seed >> 32));

  auto ctx = std::make_shared<Context>();
  ctx->cost = &cost;
  ctx->lo = bounds.lo;
  ctx->hi = bounds.hi;
  ctx->max_evals = options.max_evals;
  ctx->target = options.target;
  ctx->trace = options.trace;
  ctx->best_x.assign(dim, 0.0);

  const std::uint64_t gen64 = options.max_evals > pop ? (options.max_evals - pop) / pop : 0;
  const unsigned gen = to_unsigned(gen64);
  try {
    pagmo::population population(pagmo::problem(CostProblem{ctx}), 0u, seed);
    std::size_t placed = 0;
    for (const auto& s : options.starts) {
      if (placed == pop) break;
      pagmo::vector_double x(s.begin(), s.end());
      for (std::size_t d = 0; d < dim; ++d) x[d] = std::clamp(x[d], bounds.lo[d], bounds.hi[d]);
      population.push_back(x);
      ++placed;
    }
    for (; placed < pop; ++placed) population.push_back(population.random_decision_vector());
    if (gen > 0) evolve(kind_, gen, seed, pop, std::move(population));
  } catch (const StopEvolution&) {
    // Budget spent or target reached: the best point is in the context.
  }

  SolveResult result;
  result.evals = ctx->evals;
  result.iterations = ctx->evals > pop ? (ctx->evals - pop) / pop : 0;
  if (ctx->evals == 0) {
    result.x = options.starts.empty() ? std::vector<double>(dim) : options.starts.front();
    if (options.starts.empty()) {
      for (std::size_t d = 0; d < dim; ++d) result.x[d] = 0.5 * (bounds.lo[d] + bounds.hi[d]);
    }
    result.cost = std::numeric_limits<double>::infinity();
    return result;
  }
  result.x = ctx->best_x;
  result.cost = ctx->best;
  result.trace = std::move(ctx->trace_points);
  if (options.trace) result.trace.push_back({ctx->evals, ctx->best});
  return result;
}

const std::vector<std::string>& pagmo_algorithm_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& k : kKinds) out.emplace_back(k.name);
    return out;
  }();
  return names;
}

std::unique_ptr<Algorithm> make_pagmo_algorithm(std::string_view name, const PagmoParams& params) {
  return std::make_unique<PagmoAlgorithm>(name, params);
}

}  // namespace uvms::opt

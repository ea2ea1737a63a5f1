#pragma once
// pagmo2 algorithms behind the Algorithm interface: gwo (pagmo::gwo), pso (pagmo::pso), ga
// (pagmo::sga), aco (pagmo::gaco) and cmaes (pagmo::cmaes with force_bounds). The cost function
// is wrapped in a pagmo problem that counts evaluations; the budget is exact: the evaluation that
// would exceed max_evals is never made (the wrapper ends the evolution instead), and so is the
// one after the target was reached.
//
// Choices (DESIGN.md section 7):
//  - generations = (max_evals - pop) / pop: the initial population costs one round of pop.
//  - seeding: options.seed (reduced to 32 bits, pagmo's seed type) seeds both the population and
//    the algorithm; same seed + same starts => identical result.
//  - warm start: options.starts fill the population first (as many as fit), the rest is drawn
//    by the population's own generator (uniform in the box).
//  - pagmo has no stop hook, so the wrapper stops an evolution by throwing a private exception
//    out of fitness(); the best point seen by the wrapper is the result either way.
//  - SolveResult::iterations = evaluation rounds after the initial population, i.e.
//    (evals - pop) / pop (pagmo does not report an interrupted generation count).
//  - a zero budget returns the first start (or the box centre) with cost = +infinity.
//  - algorithm settings are pagmo's defaults except: cmaes force_bounds = true; aco kernel =
//    min(pop, 63) (gaco needs ker <= pop) and acc = 0 (pagmo's acc = 0.01 floors the kernel
//    spread: on the 30-D sphere in [-5.12, 5.12] gaco then stalls at ~9e-3 whatever the budget).
//    cmaes keeps pagmo's ftol = xtol = 1e-6 stop, so it may end well below the budget.

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "optimizer/problem.hpp"

namespace uvms::opt {

struct PagmoParams {
  /// Population size; 0 = the algorithm's default (gwo, pso, ga, aco: 50; cmaes: CMA-ES's own
  /// 4 + floor(3 ln D)). gwo needs >= 3, ga >= 2, cmaes >= 5; aco uses its archive (ker) =
  /// min(pop, 63), so any pop >= 2 is accepted.
  std::size_t pop_size = 0;
};

class PagmoAlgorithm : public Algorithm {
 public:
  enum class Kind { kGwo, kPso, kGa, kAco, kCmaes };

  /// Throws std::invalid_argument for an unknown name (the message lists the valid ones) or a
  /// population too small for the algorithm.
  PagmoAlgorithm(std::string_view name, const PagmoParams& params = {});

  std::string name() const override { return name_; }
  SolveResult solve(const CostFunction& cost, const Bounds& bounds,
                    const SolveOptions& options) const override;

  /// The population size used on a problem of dimension dim.
  std::size_t pop_size(std::size_t dim) const;

 private:
  std::string name_;
  Kind kind_;
  PagmoParams params_;
};

/// The names make_pagmo_algorithm accepts: gwo, pso, ga, aco, cmaes.
const std::vector<std::string>& pagmo_algorithm_names();

/// Throws std::invalid_argument listing the valid names when name is unknown.
std::unique_ptr<Algorithm> make_pagmo_algorithm(std::string_view name,
                                                const PagmoParams& params = {});

}  // namespace uvms::opt

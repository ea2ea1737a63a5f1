#pragma once
// One optimiser instance's solve on a snapshot (DESIGN.md sections 3 and 7), shared by
// uvms-optimizer, the in-process harness and `uvms-optimizer compare`: the algorithm named by
// the scenario on the evaluation function, warm-started from the instance's last solution,
// with migrants and the feasible Riccati seed among the starts.

#include <cstdint>
#include <memory>
#include <vector>

#include "config/scenario.hpp"
#include "controller/laws.hpp"
#include "model/model.hpp"
#include "optimizer/evaluation.hpp"
#include "optimizer/problem.hpp"

namespace uvms::opt {

/// The algorithm of `optimizer.algorithm` (or `a`) with the scenario's parameters.
std::unique_ptr<Algorithm> make_algorithm(config::OptAlgorithm a, const config::Scenario& s);

/// Seed of instance `instance`'s solve of period `period` (splitmix64 of the three).
std::uint64_t solve_seed(std::uint64_t scenario_seed, int instance, std::uint64_t period);

/// What one solve produced.
struct Solution {
  control::GainSet gains;    ///< K derived; seq/instance/period/state_seq/cost/feasible set
  Evaluation eval;           ///< of the best point
  std::vector<double> x;     ///< the best point
  std::uint64_t evals = 0;
  std::vector<TracePoint> trace;
};

class GainsSolver {
 public:
  /// `nominal` must outlive the solver. instance: this instance's id (seed, gains.instance).
  GainsSolver(const model::Model& nominal, const config::Scenario& s, int instance);
  GainsSolver(const model::Model& nominal, const config::Scenario& s, int instance,
              config::OptAlgorithm algorithm);

  /// Solves period `period` on snap. Starts, in order: this instance's last solution (warm
  /// start), the migrants (other instances' solutions of the previous period), and the feasible
  /// seed (unless `optimizer.seed_start` is false). max_evals = 0: the scenario's budget.
  Solution solve(const Snapshot& snap, std::uint64_t period,
                 const std::vector<std::vector<double>>& migrants = {},
                 std::uint64_t max_evals = 0, bool trace = false);

  /// The options solve() runs with on the prepared snapshot: budget (0: the scenario's), the
  /// period's seed, the starts in solve()'s order (`warm` if given and non-empty, the migrants
  /// of the right length, the feasible seed unless `optimizer.seed_start` is false) and the
  /// feasibility threshold. `uvms-optimizer compare` times a solve with exactly these.
  SolveOptions options(std::uint64_t period, const std::vector<double>* warm,
                       const std::vector<std::vector<double>>& migrants,
                       std::uint64_t max_evals, bool trace) const;

  Evaluator& evaluator() { return evaluator_; }
  const Algorithm& algorithm() const { return *algorithm_; }
  int instance() const { return instance_; }
  /// Drops the warm start (the next solve starts from the seed and migrants only).
  void reset() { last_.clear(); }

 private:
  config::Scenario scenario_;
  Evaluator evaluator_;
  std::unique_ptr<Algorithm> algorithm_;
  int instance_;
  std::vector<double> last_;
  std::uint64_t solves_ = 0;
};

}  // namespace uvms::opt

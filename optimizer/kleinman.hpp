#pragma once
// Structured algorithms on the evaluation function's decision vector (optimizer/evaluation.hpp,
// either parametrization): they build candidates from Riccati designs instead of searching the
// box blindly, and spend their evaluations through the same cost function as every other
// algorithm. A candidate counts as feasible when its cost is below
// SolveOptions::feasible_below (the evaluator's infeasible offset).
//
// `kleinman` (DESIGN.md section 7): the conventional design. P, V stay at the scenario's
// defaults; per DOF K comes from the weighted Riccati design at a common level g
// (s_i = g / gamma*_i), sent as its feasible LMI seed (X = (1 - 1e-3) P^-1, W = K X);
// bisection on g in (max_i gamma*_i, s_max min_i gamma*_i] for the smallest g whose candidate
// is feasible (torque, sampled loop). It cannot move P, V: what online tuning adds is the
// difference to the others.
//
// `reference` (DESIGN.md sections 7 and 10.2): the best attainable value of the same function.
// The per-DOF problem without torque is the same for every DOF of a weight group: minimise the
// design's gamma over (p, v) in the box subject to the sampled-loop bound, with K from the
// Riccati design at (1 + 1e-3) gamma*(p, v). It is tabulated once per algorithm object and
// group on a log grid of kGrid x kGrid (p, v) points. A solve then bisects on a common level g:
// each DOF takes, among the grid points with gamma <= g, the one with the smallest p (the
// least torque for a given error; then the smallest v), and the candidate is evaluated with
// the real cost. Then each DOF in turn lowers its own level by bisection while the candidate
// stays feasible and the cost falls (the structured cost's epsilon sum). The result is
// cross-checked by CMA-ES starts (pagmo cmaes) from it and from the other starts with the
// remaining budget; the best point wins.

#include <array>
#include <vector>

#include "config/scenario.hpp"
#include "optimizer/evaluation.hpp"
#include "optimizer/problem.hpp"

namespace uvms::opt {

class KleinmanAlgorithm : public Algorithm {
 public:
  explicit KleinmanAlgorithm(const config::Scenario& s);
  std::string name() const override { return "kleinman"; }
  SolveResult solve(const CostFunction& cost, const Bounds& bounds,
                    const SolveOptions& options) const override;

 private:
  config::GainsSection gains_;
  DesignSpace space_;
};

/// One tabulated per-DOF design of `reference`.
struct DofDesign {
  double p = 0, v = 0;
  double gamma = 0;  ///< the LMI gamma of the design at (1 + 1e-3) gamma*(p, v)
};

class ReferenceAlgorithm : public Algorithm {
 public:
  static constexpr int kGrid = 48;
  /// Level factor of the tabulated designs.
  static constexpr double kTableFactor = 1.0 + 1e-3;
  /// dt: the control period (s) of the sampled-loop bound rho_max. cmaes_starts of at most
  /// start_evals evaluations each cross-check the bisection (0: none).
  ReferenceAlgorithm(const config::Scenario& s, double dt, double rho_max, int cmaes_starts = 20,
                     int start_evals = 20000);
  std::string name() const override { return "reference"; }
  SolveResult solve(const CostFunction& cost, const Bounds& bounds,
                    const SolveOptions& options) const override;
  /// The feasible per-DOF designs of weight group g (0 vehicle, 1 arm), sorted by gamma.
  const std::vector<DofDesign>& table(int group = 0) const {
    return tables_[static_cast<std::size_t>(group)];
  }

 private:
  DesignSpace space_;
  int cmaes_starts_;
  int start_evals_;
  std::array<std::vector<DofDesign>, 2> tables_;
};

}  // namespace uvms::opt

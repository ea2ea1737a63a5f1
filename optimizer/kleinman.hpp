#pragma once
// Structured algorithms on the evaluation function's decision vector (optimizer/evaluation.hpp
// layout): they build candidates from Riccati designs instead of searching the box blindly, and
// spend their evaluations through the same cost function as every other algorithm.
//
// `kleinman` (DESIGN.md section 7): the conventional design. P, V stay at the scenario's
// defaults; per DOF K comes from the H-infinity Riccati solver of the controller library
// (controller/riccati.hpp) at a common level g, sent as its feasible LMI seed
// (X = (1 - 1e-3) P^-1, W = K X); bisection on g in (max_i gamma*_i, 1) for the smallest g whose
// candidate is feasible (torque, sampled loop). It cannot move P, V: what online tuning adds is
// the difference to the others.
//
// `reference` (DESIGN.md section 7): the best attainable value of the same function. The
// per-DOF problem without torque is the same for every DOF: minimise the design's gamma over
// (p, v) in the box subject to the sampled-loop bound, with K from the Riccati design at
// (1 + 1e-3) gamma*(p, v). It is tabulated once per algorithm object on a log grid of
// kGrid x kGrid (p, v) points. A solve then bisects on a common gamma level g: each DOF takes,
// among the grid points with gamma <= g, the one with the smallest p (the least torque for a
// given error), and the candidate is evaluated with the real cost (torque on the frozen
// horizon, everything). The result is cross-checked by CMA-ES starts (pagmo cmaes) from it and
// from the other starts with the remaining budget; the best point wins.

#include <vector>

#include "config/control_section.hpp"
#include "optimizer/problem.hpp"

namespace uvms::opt {

class KleinmanAlgorithm : public Algorithm {
 public:
  explicit KleinmanAlgorithm(const config::GainsSection& gains);
  std::string name() const override { return "kleinman"; }
  SolveResult solve(const CostFunction& cost, const Bounds& bounds,
                    const SolveOptions& options) const override;

 private:
  config::GainsSection gains_;
};

/// One tabulated per-DOF design of `reference`.
struct DofDesign {
  double p = 0, v = 0;
  double l11 = 0, l21 = 0, l22 = 0, w1 = 0, w2 = 0;
  double gamma = 0;  ///< the LMI gamma of (p, v, X, W)
};

class ReferenceAlgorithm : public Algorithm {
 public:
  static constexpr int kGrid = 48;
  /// dt: the control period (s) of the sampled-loop bound rho_max. cmaes_starts of at most
  /// start_evals evaluations each cross-check the bisection (0: none).
  ReferenceAlgorithm(const config::GainsSection& gains, double dt, double rho_max,
                     int cmaes_starts = 20, int start_evals = 20000);
  std::string name() const override { return "reference"; }
  SolveResult solve(const CostFunction& cost, const Bounds& bounds,
                    const SolveOptions& options) const override;
  /// The feasible per-DOF designs, sorted by gamma.
  const std::vector<DofDesign>& table() const { return table_; }

 private:
  config::GainsSection gains_;
  int cmaes_starts_;
  int start_evals_;
  std::vector<DofDesign> table_;
};

}  // namespace uvms::opt

#pragma once
// The one interface every optimisation algorithm works on (DESIGN.md section 7): a box-bounded
// minimisation of a cost over a fixed-length vector of doubles, with a budget counted in
// evaluations (never wall time), a seed, and warm-start points. No DDS, no clock, no logging.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace uvms::opt {

/// Box bounds: lo[d] <= x[d] <= hi[d], lo[d] < hi[d] for every dimension.
struct Bounds {
  std::vector<double> lo, hi;
  std::size_t dim() const { return lo.size(); }
};

/// The cost to minimise. Called with a pointer to dim() doubles inside the bounds; returns a
/// finite value (an infeasible point gets a large finite cost, never NaN). Algorithms call it
/// from the thread that called solve(), one point at a time.
using CostFunction = std::function<double(const double* x)>;

/// One point of the convergence trace: the best cost after `evals` evaluations.
struct TracePoint {
  std::uint64_t evals = 0;
  double best = 0;
};

struct SolveOptions {
  std::uint64_t max_evals = 20000;  ///< budget; a solve never exceeds it
  std::uint64_t seed = 1;           ///< same seed, same starts => identical result
  /// Points to place into the initial population (warm start, feasible seed, migrants), in
  /// order of preference; each has dim() entries and lies inside the bounds. The rest of the
  /// population is drawn uniformly in the box from the seed.
  std::vector<std::vector<double>> starts;
  /// Stop early once the best cost is <= this (counts the evaluation that reached it).
  double target = -1e300;
  /// Record a trace point whenever the best improves (and at the end).
  bool trace = false;
  /// Costs below this are feasible (the evaluation function's infeasible offset); the
  /// structured algorithms (kleinman, reference) bisect on it.
  double feasible_below = 1.0;
};

struct SolveResult {
  std::vector<double> x;  ///< best point found
  double cost = 0;        ///< its cost
  std::uint64_t evals = 0;  ///< evaluations used (<= max_evals)
  std::uint64_t iterations = 0;  ///< the algorithm's own outer iterations / generations
  std::vector<TracePoint> trace;
};

/// An algorithm: stateless apart from its parameters; solve() may be called repeatedly.
class Algorithm {
 public:
  virtual ~Algorithm() = default;
  virtual std::string name() const = 0;
  virtual SolveResult solve(const CostFunction& cost, const Bounds& bounds,
                            const SolveOptions& options) const = 0;
};

}  // namespace uvms::opt

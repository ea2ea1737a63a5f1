#include "optimizer/wolf_pack.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace uvms::opt {
namespace {

constexpr double kSinSkip = 1e-12;  // |sin| below this: the trial is the wolf's own point

void check_bounds(const Bounds& bounds) {
  if (bounds.lo.size() != bounds.hi.size() || bounds.lo.empty()) {
    throw std::invalid_argument("wolf_pack: bounds need lo and hi of the same non-zero length (lo " +
                                std::to_string(bounds.lo.size()) + ", hi " +
                                std::to_string(bounds.hi.size()) + ")");
  }
  for (std::size_t d = 0; d < bounds.lo.size(); ++d) {
    if (!(bounds.lo[d] < bounds.hi[d]) || !std::isfinite(bounds.lo[d]) ||
        !std::isfinite(bounds.hi[d])) {
      throw std::invalid_argument("wolf_pack: bounds need finite lo[d] < hi[d]; dimension " +
                                  std::to_string(d) + " has lo " + std::to_string(bounds.lo[d]) +
                                  ", hi " + std::to_string(bounds.hi[d]));
    }
  }
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("WolfPackParams: " + what);
}

// Uniform in [0, 1) from the top 53 bits: portable, unlike std::uniform_real_distribution.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// One solve: the pack's state lives here, allocated once; the phases never allocate.
class Pack {
 public:
  Pack(const WolfPackParams& p, const CostFunction& cost, const Bounds& bounds,
       const SolveOptions& options)
      : p_(p),
        cost_(cost),
        bounds_(bounds),
        options_(options),
        der_(derive(p, bounds)),
        dim_(bounds.dim()),
        rng_(options.seed),
        pos_(p.n * bounds.dim()),
        fit_(p.n, std::numeric_limits<double>::infinity()),
        order_(p.n),
        trial_(bounds.dim()),
        sin_(p.t_max + 1),
        rho_(p.renewal_rho0) {
    for (std::size_t t = 1; t <= p.t_max; ++t) {
      sin_[t] = std::sin(2.0 * std::numbers::pi * static_cast<double>(t) /
                         static_cast<double>(p.t_max));
    }
  }

  SolveResult run() {
    SolveResult result;
    const std::size_t n_init = initialise();
    if (n_init == 0) {
      // Zero budget: nothing could be evaluated.
      result.x = options_.starts.empty() ? centre() : options_.starts.front();
      result.cost = std::numeric_limits<double>::infinity();
      return result;
    }
    std::uint64_t iterations = 0;
    // A short budget may leave part of the pack unevaluated; the phases then run on the
    // evaluated wolves only, but there is no budget left for them anyway.
    if (n_init == p_.n) {
      for (; iterations < p_.num_max && !stop_; ++iterations) {
        rank();
        search();
        call();
        besiege();
        renew();
      }
    }
    result.x.assign(wolf(leader_), wolf(leader_) + dim_);
    result.cost = fit_[leader_];
    result.evals = evals_;
    result.iterations = iterations;
    if (options_.trace) trace_.push_back({evals_, fit_[leader_]});
    result.trace = std::move(trace_);
    return result;
  }

 private:
  double* wolf(std::size_t i) { return pos_.data() + i * dim_; }

  std::vector<double> centre() const {
    std::vector<double> c(dim_);
    for (std::size_t d = 0; d < dim_; ++d) c[d] = 0.5 * (bounds_.lo[d] + bounds_.hi[d]);
    return c;
  }

  void clip(double* x) const {
    for (std::size_t d = 0; d < dim_; ++d) x[d] = std::clamp(x[d], bounds_.lo[d], bounds_.hi[d]);
  }

  // Evaluates x unless the budget is spent; keeps the best-so-far, trace and stop flag.
  bool evaluate(const double* x, double& c) {
    if (stop_ || evals_ >= options_.max_evals) {
      stop_ = true;
      return false;
    }
    c = cost_(x);
    ++evals_;
    if (c < best_) {
      best_ = c;
      if (options_.trace) trace_.push_back({evals_, c});
    }
    if (best_ <= options_.target || evals_ >= options_.max_evals) stop_ = true;
    return true;
  }

  // Moves trial_ into wolf i with cost c; makes it the leader when it beats the leader.
  // Returns true when wolf i became the leader.
  bool accept(std::size_t i, double c) {
    std::copy(trial_.begin(), trial_.end(), wolf(i));
    fit_[i] = c;
    if (c < fit_[leader_]) {
      leader_ = i;
      return true;
    }
    return false;
  }

  std::size_t initialise() {
    std::size_t i = 0;
    for (const auto& s : options_.starts) {
      if (i == p_.n) break;
      if (s.size() != dim_) {
        throw std::invalid_argument("wolf_pack: start point " + std::to_string(i) + " has " +
                                    std::to_string(s.size()) + " entries, the bounds have " +
                                    std::to_string(dim_));
      }
      std::copy(s.begin(), s.end(), wolf(i));
      clip(wolf(i));
      ++i;
    }
    for (; i < p_.n; ++i) {
      double* x = wolf(i);
      for (std::size_t d = 0; d < dim_; ++d) {
        x[d] = bounds_.lo[d] + uniform01(rng_) * (bounds_.hi[d] - bounds_.lo[d]);
      }
      clip(x);  // lo + u (hi - lo) may round up to hi + ulp
    }
    std::size_t evaluated = 0;
    for (; evaluated < p_.n; ++evaluated) {
      double c = 0;
      if (!evaluate(wolf(evaluated), c)) break;
      fit_[evaluated] = c;
      if (evaluated == 0 || c < fit_[leader_]) leader_ = evaluated;
    }
    return evaluated;
  }

  // Ranks the pack by cost (ties by index, for determinism); order_[0] is the leader.
  void rank() {
    for (std::size_t i = 0; i < p_.n; ++i) order_[i] = i;
    std::sort(order_.begin(), order_.end(), [this](std::size_t a, std::size_t b) {
      return fit_[a] < fit_[b] || (fit_[a] == fit_[b] && a < b);
    });
    leader_ = order_[0];
  }

  // Eq. 32: each searching wolf scouts along sin(2 pi t / T_max) step_a, greedily.
  void search() {
    for (std::size_t r = 1; r <= der_.n_searching && !stop_; ++r) {
      const std::size_t i = order_[r];
      if (i == leader_) continue;
      for (std::size_t t = 1; t <= p_.t_max; ++t) {
        if (std::abs(sin_[t]) < kSinSkip) continue;
        const double* x = wolf(i);
        for (std::size_t d = 0; d < dim_; ++d) trial_[d] = x[d] + sin_[t] * der_.step_a[d];
        clip(trial_.data());
        double c = 0;
        if (!evaluate(trial_.data(), c)) return;
        if (c < fit_[i] && accept(i, c)) break;  // it leads now: stop scouting
      }
    }
  }

  // Eq. 33: each encircling wolf runs to the leader by step_b per dimension until it is
  // within d_near (eq. 34) or K_max steps are done; every step is taken and evaluated.
  void call() {
    for (std::size_t r = der_.n_searching + 1; r < p_.n && !stop_; ++r) {
      const std::size_t j = order_[r];
      if (j == leader_) continue;
      for (std::size_t k = 0; k < p_.k_max; ++k) {
        const double* g = wolf(leader_);
        const double* x = wolf(j);
        if (wolf_distance(x, g, dim_) <= der_.d_near) break;
        bool on_leader = true;
        for (std::size_t d = 0; d < dim_; ++d) {
          const double gap = g[d] - x[d];
          trial_[d] = std::abs(gap) <= der_.step_b[d] ? g[d]
                                                      : x[d] + std::copysign(der_.step_b[d], gap);
          on_leader = on_leader && trial_[d] == g[d];
        }
        clip(trial_.data());
        double c = fit_[leader_];  // landing on the leader: its cost is known
        if (!on_leader && !evaluate(trial_.data(), c)) return;
        if (accept(j, c)) break;  // it leads now: the others run to it
      }
    }
  }

  // Eq. 35: each encircling wolf besieges the leader G with x + lambda step_c |G - x|,
  // lambda ~ U[-1, 1] per dimension and step; greedy.
  void besiege() {
    for (std::size_t r = der_.n_searching + 1; r < p_.n && !stop_; ++r) {
      const std::size_t j = order_[r];
      if (j == leader_) continue;
      for (std::size_t e = 0; e < p_.e_max; ++e) {
        const double* g = wolf(leader_);
        const double* x = wolf(j);
        bool moved = false, on_leader = true;
        for (std::size_t d = 0; d < dim_; ++d) {
          const double lambda = 2.0 * uniform01(rng_) - 1.0;
          trial_[d] = x[d] + lambda * der_.step_c[d] * std::abs(g[d] - x[d]);
          on_leader = on_leader && x[d] == g[d];
        }
        if (on_leader) break;  // sitting on the leader: no besieging move exists
        clip(trial_.data());
        for (std::size_t d = 0; d < dim_ && !moved; ++d) moved = trial_[d] != x[d];
        if (!moved) continue;
        double c = 0;
        if (!evaluate(trial_.data(), c)) return;
        if (c < fit_[j] && accept(j, c)) break;
      }
    }
  }

  // "Strong survive": the n_renewed worst wolves are redrawn uniformly in leader +- radius,
  // each around the leader of the moment (a renewed wolf that beats the leader leads at once).
  // The radius follows the 1/5 success rule of the (1+1)-ES, draw by draw.
  void renew() {
    if (stop_ || der_.n_renewed == 0) return;
    rank();
    const double up = p_.renewal_step;
    const double down = up * p_.renewal_target_success / (1.0 - p_.renewal_target_success);
    for (std::size_t r = 0; r < der_.n_renewed && !stop_; ++r) {
      const std::size_t i = order_[p_.n - 1 - r];
      const double* g = wolf(leader_);
      for (std::size_t d = 0; d < dim_; ++d) {
        trial_[d] = g[d] + (2.0 * uniform01(rng_) - 1.0) * rho_ * (bounds_.hi[d] - bounds_.lo[d]);
      }
      clip(trial_.data());
      double c = 0;
      if (!evaluate(trial_.data(), c)) break;
      rho_ *= std::exp(accept(i, c) ? up : -down);
      rho_ = std::clamp(rho_, p_.renewal_rho_min, 1.0);
    }
  }

  const WolfPackParams& p_;
  const CostFunction& cost_;
  const Bounds& bounds_;
  const SolveOptions& options_;
  const WolfPackDerived der_;
  const std::size_t dim_;
  std::mt19937_64 rng_;
  std::vector<double> pos_;         // n x dim, row per wolf
  std::vector<double> fit_;         // cost per wolf
  std::vector<std::size_t> order_;  // wolves ranked by cost
  std::vector<double> trial_;
  std::vector<double> sin_;  // sin(2 pi t / T_max), t = 1..T_max
  double rho_;
  std::size_t leader_ = 0;
  std::uint64_t evals_ = 0;
  double best_ = std::numeric_limits<double>::infinity();
  bool stop_ = false;
  std::vector<TracePoint> trace_;
};

}  // namespace

WolfPackDerived derive(const WolfPackParams& params, const Bounds& bounds) {
  check_bounds(bounds);
  WolfPackDerived out;
  const auto n = static_cast<double>(params.n);
  out.n_searching = static_cast<std::size_t>(std::llround(params.alpha * n));
  out.n_encircling = params.n - out.n_searching - 1;
  out.n_renewed = static_cast<std::size_t>(
      std::llround(params.beta * static_cast<double>(out.n_encircling)));
  const std::size_t dim = bounds.dim();
  out.step_a.resize(dim);
  out.step_b.resize(dim);
  out.step_c.resize(dim);
  double range_sum = 0;
  for (std::size_t d = 0; d < dim; ++d) {
    const double range = std::abs(bounds.hi[d] - bounds.lo[d]);
    out.step_a[d] = params.s * range;
    out.step_b[d] = 2.0 * out.step_a[d];
    out.step_c[d] = 0.5 * out.step_a[d];
    range_sum += range;
  }
  out.d_near = range_sum / (static_cast<double>(dim) * params.omega);
  return out;
}

double wolf_distance(const double* a, const double* b, std::size_t dim) {
  double sum = 0;
  for (std::size_t d = 0; d < dim; ++d) sum += std::abs(a[d] - b[d]);
  return dim == 0 ? 0.0 : sum / static_cast<double>(dim);
}

WolfPack::WolfPack(const WolfPackParams& params) : params_(params) {
  const WolfPackParams& p = params_;
  require(p.num_max >= 1, "num_max (global iterations) must be >= 1");
  require(p.n >= 3, "n (wolves) must be >= 3: a leader, a searching and an encircling wolf");
  require(p.t_max >= 1, "t_max (searching repetitions) must be >= 1");
  require(p.alpha > 0 && p.alpha < 1, "alpha (searching fraction) must be in (0, 1)");
  require(p.omega > 0 && std::isfinite(p.omega), "omega (distance factor) must be > 0");
  require(p.s > 0 && std::isfinite(p.s), "s (step length factor) must be > 0");
  require(p.beta >= 0 && p.beta <= 1, "beta (renewal fraction) must be in [0, 1]");
  const auto n_s = static_cast<std::size_t>(std::llround(p.alpha * static_cast<double>(p.n)));
  require(n_s >= 1 && n_s + 2 <= p.n,
          "alpha * n must round to between 1 and n - 2 searching wolves (got " +
              std::to_string(n_s) + " of n = " + std::to_string(p.n) + ")");
  require(p.renewal_rho0 > 0 && p.renewal_rho0 <= 1, "renewal_rho0 must be in (0, 1]");
  require(p.renewal_rho_min > 0 && p.renewal_rho_min <= p.renewal_rho0,
          "renewal_rho_min must be in (0, renewal_rho0]");
  require(p.renewal_target_success > 0 && p.renewal_target_success < 1,
          "renewal_target_success must be in (0, 1)");
  require(p.renewal_step > 0 && std::isfinite(p.renewal_step), "renewal_step must be > 0");
}

SolveResult WolfPack::solve(const CostFunction& cost, const Bounds& bounds,
                            const SolveOptions& options) const {
  check_bounds(bounds);
  if (!cost) throw std::invalid_argument("wolf_pack: empty cost function");
  Pack pack(params_, cost, bounds, options);
  return pack.run();
}

}  // namespace uvms::opt

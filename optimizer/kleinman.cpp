#include "optimizer/kleinman.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "controller/riccati.hpp"
#include "optimizer/evaluation.hpp"
#include "optimizer/pagmo_algorithms.hpp"

namespace uvms::opt {

namespace {

// Writes one DOF's (p, v, X seed, W seed) of the design at gamma into x (clamped to the box);
// false if the design is infeasible.
bool put_design(double p, double v, double gamma, const Bounds& b, int dof, double* x) {
  const auto d = control::solve_hinf_riccati(p, v, gamma);
  if (!d.feasible) return false;
  const auto seed = control::lmi_feasible_seed(d);
  if (!seed.valid) return false;
  const double l11 = std::sqrt(seed.X(0, 0));
  const double l21 = seed.X(0, 1) / l11;
  const double l22 = std::sqrt(std::max(seed.X(1, 1) - l21 * l21, 0.0));
  const double vals[kPerDof] = {p, v, l11, l21, l22, seed.W(0), seed.W(1)};
  for (int j = 0; j < kPerDof; ++j) {
    const auto k = static_cast<std::size_t>(kPerDof * dof + j);
    x[k] = std::clamp(vals[j], b.lo[k], b.hi[k]);
  }
  return true;
}

struct Budget {
  const CostFunction& cost;
  const SolveOptions& options;
  SolveResult& result;
  bool exhausted() const { return result.evals >= options.max_evals || result.cost <= options.target; }
  // Evaluates x; keeps it if best. False when the budget was already spent.
  bool eval(const std::vector<double>& x, double* out = nullptr) {
    if (exhausted()) return false;
    const double c = cost(x.data());
    ++result.evals;
    if (out) *out = c;
    if (result.x.empty() || c < result.cost) {
      result.x = x;
      result.cost = c;
      if (options.trace) result.trace.push_back({result.evals, c});
    }
    return true;
  }
};

SolveResult start_result() {
  SolveResult r;
  r.cost = std::numeric_limits<double>::infinity();
  return r;
}

void finish(SolveResult& r, const SolveOptions& o) {
  if (o.trace) r.trace.push_back({r.evals, r.cost});
}

}  // namespace

KleinmanAlgorithm::KleinmanAlgorithm(const config::GainsSection& gains) : gains_(gains) {}

SolveResult KleinmanAlgorithm::solve(const CostFunction& cost, const Bounds& bounds,
                                     const SolveOptions& options) const {
  SolveResult r = start_result();
  Budget budget{cost, options, r};
  for (const auto& s : options.starts) budget.eval(s);
  double lo = 0;
  for (int i = 0; i < kDof; ++i) {
    lo = std::max(lo, control::gamma_star(gains_.p[static_cast<std::size_t>(i)],
                                          gains_.v[static_cast<std::size_t>(i)]));
  }
  std::vector<double> x(kDim);
  auto candidate = [&](double g) {
    for (int i = 0; i < kDof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (!put_design(gains_.p[k], gains_.v[k], g, bounds, i, x.data())) return false;
    }
    return true;
  };
  // A feasible cost is < 1 for the H-infinity laws (the evaluation's offset).
  double hi = std::min(0.999, gains_.gamma_factor * lo);
  double c = 0;
  while (candidate(hi) && budget.eval(x, &c) && c >= 1.0 && hi < 0.999) {
    hi = std::min(0.999, 1.5 * hi);  // the default level is infeasible: loosen
  }
  for (int it = 0; it < 60 && hi - lo > 1e-6 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (!candidate(mid)) {
      lo = mid;
      continue;
    }
    if (!budget.eval(x, &c)) break;
    (c < 1.0 ? hi : lo) = mid;
    ++r.iterations;
  }
  finish(r, options);
  return r;
}

ReferenceAlgorithm::ReferenceAlgorithm(const config::GainsSection& gains, double dt,
                                       double rho_max, int cmaes_starts, int start_evals)
    : gains_(gains), cmaes_starts_(cmaes_starts), start_evals_(start_evals) {
  for (int a = 0; a < kGrid; ++a) {
    const double p = gains.p_min * std::pow(gains.p_max / gains.p_min, a / (kGrid - 1.0));
    for (int b = 0; b < kGrid; ++b) {
      const double v = gains.v_min * std::pow(gains.v_max / gains.v_min, b / (kGrid - 1.0));
      const auto d = control::solve_hinf_riccati(p, v, (1 + 1e-3) * control::gamma_star(p, v));
      if (!d.feasible) continue;
      const auto seed = control::lmi_feasible_seed(d);
      if (!seed.valid) continue;
      DofDesign dd{.p = p, .v = v};
      dd.l11 = std::clamp(std::sqrt(seed.X(0, 0)), gains.chol_diag_min, gains.chol_diag_max);
      dd.l21 = std::clamp(seed.X(0, 1) / std::sqrt(seed.X(0, 0)), -gains.chol_off_max,
                          gains.chol_off_max);
      dd.l22 = std::clamp(std::sqrt(std::max(seed.X(1, 1) - dd.l21 * dd.l21, 0.0)),
                          gains.chol_diag_min, gains.chol_diag_max);
      dd.w1 = std::clamp(seed.W(0), -gains.w_max, gains.w_max);
      dd.w2 = std::clamp(seed.W(1), -gains.w_max, gains.w_max);
      double ex = 0, k1 = 0, k2 = 0;
      const double g2 = dof_gamma2(p, v, dd.l11, dd.l21, dd.l22, dd.w1, dd.w2, &ex, &k1, &k2);
      if (ex != 0) continue;  // clamping broke the LMI
      if (sampled_spectral_radius(-p + k1, -v + k2, dt) > rho_max) continue;
      dd.gamma = std::sqrt(g2);
      table_.push_back(dd);
    }
  }
  std::sort(table_.begin(), table_.end(),
            [](const DofDesign& x, const DofDesign& y) { return x.gamma < y.gamma; });
}

SolveResult ReferenceAlgorithm::solve(const CostFunction& cost, const Bounds& bounds,
                                      const SolveOptions& options) const {
  SolveResult r = start_result();
  Budget budget{cost, options, r};
  for (const auto& s : options.starts) budget.eval(s);
  if (!table_.empty()) {
    // For level g: each DOF the smallest-p design with gamma <= g.
    std::vector<double> x(kDim);
    auto candidate = [&](double g) {
      const DofDesign* pick = nullptr;
      for (const auto& d : table_) {
        if (d.gamma > g) break;
        if (!pick || d.p < pick->p) pick = &d;
      }
      if (!pick) return false;
      for (int i = 0; i < kDof; ++i) {
        const double vals[kPerDof] = {pick->p, pick->v, pick->l11, pick->l21,
                                      pick->l22, pick->w1, pick->w2};
        for (int j = 0; j < kPerDof; ++j) {
          const auto k = static_cast<std::size_t>(kPerDof * i + j);
          x[k] = std::clamp(vals[j], bounds.lo[k], bounds.hi[k]);
        }
      }
      return true;
    };
    double lo = table_.front().gamma, hi = table_.back().gamma, c = 0;
    if (candidate(lo) && budget.eval(x, &c) && c < 1.0) {
      hi = lo;  // the unconstrained best is feasible: done
    } else {
      for (int it = 0; it < 40 && hi - lo > 1e-4 * hi; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (!candidate(mid) || !budget.eval(x, &c)) break;
        (c < 1.0 ? hi : lo) = mid;
        ++r.iterations;
      }
    }
  }
  // Cross-check: CMA-ES starts with what is left of the budget.
  if (cmaes_starts_ > 0 && !budget.exhausted()) {
    const PagmoAlgorithm cmaes("cmaes");
    for (int k = 0; k < cmaes_starts_ && !budget.exhausted(); ++k) {
      SolveOptions o;
      const std::uint64_t left = options.max_evals - r.evals;
      const std::uint64_t share = left / static_cast<std::uint64_t>(cmaes_starts_ - k);
      o.max_evals = std::min<std::uint64_t>(static_cast<std::uint64_t>(start_evals_), share);
      if (o.max_evals < 20) break;
      o.seed = options.seed + 7919u * static_cast<std::uint64_t>(k + 1);
      o.target = options.target;
      if (k == 0 && !r.x.empty()) o.starts.push_back(r.x);
      const SolveResult s = cmaes.solve(cost, bounds, o);
      const std::uint64_t base = r.evals;
      r.evals += s.evals;
      if (s.cost < r.cost) {
        r.cost = s.cost;
        r.x = s.x;
        if (options.trace) r.trace.push_back({base + s.evals, s.cost});
      }
    }
  }
  finish(r, options);
  return r;
}

}  // namespace uvms::opt

#include "optimizer/kleinman.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "controller/riccati.hpp"
#include "optimizer/pagmo_algorithms.hpp"

namespace uvms::opt {

namespace {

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

int group_of(int dof) { return dof < 6 ? 0 : 1; }

}  // namespace

KleinmanAlgorithm::KleinmanAlgorithm(const config::Scenario& s) : gains_(s.gains), space_(s) {}

SolveResult KleinmanAlgorithm::solve(const CostFunction& cost, const Bounds& /*bounds*/,
                                     const SolveOptions& options) const {
  SolveResult r = start_result();
  Budget budget{cost, options, r};
  for (const auto& s : options.starts) budget.eval(s);
  std::array<double, kDof> gs{};
  double lo = 0, gs_min = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    gs[k] = control::gamma_star(gains_.p[k], gains_.v[k], space_.weights()[k]);
    lo = std::max(lo, gs[k]);
    gs_min = std::min(gs_min, gs[k]);
  }
  // Every s_i = g / gamma*_i within [kMinLevelFactor, s_max].
  lo *= kMinLevelFactor;
  const double g_max = space_.s_max() * gs_min;
  std::vector<double> x(static_cast<std::size_t>(space_.dim()));
  auto candidate = [&](double g) {
    for (int i = 0; i < kDof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (!space_.put_design(i, gains_.p[k], gains_.v[k], g / gs[k], x.data())) return false;
    }
    return true;
  };
  const double feasible = options.feasible_below;
  double hi = std::min(g_max, gains_.gamma_factor * lo);
  double c = 0;
  while (candidate(hi) && budget.eval(x, &c) && c >= feasible && hi < g_max) {
    hi = std::min(g_max, 1.5 * hi);  // the default level is infeasible: loosen
  }
  for (int it = 0; it < 60 && hi - lo > 1e-6 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (!candidate(mid)) {
      lo = mid;
      continue;
    }
    if (!budget.eval(x, &c)) break;
    (c < feasible ? hi : lo) = mid;
    ++r.iterations;
  }
  finish(r, options);
  return r;
}

ReferenceAlgorithm::ReferenceAlgorithm(const config::Scenario& s, double dt, double rho_max,
                                       int cmaes_starts, int start_evals)
    : space_(s), cmaes_starts_(cmaes_starts), start_evals_(start_evals) {
  const auto& gains = s.gains;
  for (int group = 0; group < 2; ++group) {
    const control::HinfWeights& w = space_.weights()[group == 0 ? 0u : 6u];
    auto& table = tables_[static_cast<std::size_t>(group)];
    for (int a = 0; a < kGrid; ++a) {
      const double p = gains.p_min * std::pow(gains.p_max / gains.p_min, a / (kGrid - 1.0));
      for (int b = 0; b < kGrid; ++b) {
        const double v = gains.v_min * std::pow(gains.v_max / gains.v_min, b / (kGrid - 1.0));
        const DofDesignVars d = structured_design(p, v, kTableFactor, w);
        if (!d.valid) continue;
        double ex = 0, k1 = 0, k2 = 0;
        const double g2 = dof_gamma2_x(p, v, d.x11, d.x12, d.x22, d.w1, d.w2, w, &ex, &k1, &k2);
        if (ex != 0) continue;
        if (sampled_spectral_radius(-p + k1, -v + k2, dt) > rho_max) continue;
        table.push_back(DofDesign{.p = p, .v = v, .gamma = std::sqrt(g2)});
      }
    }
    std::sort(table.begin(), table.end(),
              [](const DofDesign& x, const DofDesign& y) { return x.gamma < y.gamma; });
  }
}

SolveResult ReferenceAlgorithm::solve(const CostFunction& cost, const Bounds& bounds,
                                      const SolveOptions& options) const {
  SolveResult r = start_result();
  Budget budget{cost, options, r};
  for (const auto& s : options.starts) budget.eval(s);
  const double feasible = options.feasible_below;
  // For level g: DOF i's smallest-p (then smallest-v) design with gamma <= g.
  auto pick = [&](int dof, double g) -> const DofDesign* {
    const DofDesign* best = nullptr;
    for (const auto& d : tables_[static_cast<std::size_t>(group_of(dof))]) {
      if (d.gamma > g) break;
      if (!best || d.p < best->p || (d.p == best->p && d.v < best->v)) best = &d;
    }
    return best;
  };
  std::vector<double> x(static_cast<std::size_t>(space_.dim()));
  auto put = [&](int dof, double g) {
    const DofDesign* d = pick(dof, g);
    return d != nullptr && space_.put_design(dof, d->p, d->v, kTableFactor, x.data());
  };
  auto candidate = [&](double g) {
    for (int i = 0; i < kDof; ++i) {
      if (!put(i, g)) return false;
    }
    return true;
  };
  if (!tables_[0].empty() && !tables_[1].empty()) {
    double lo = std::max(tables_[0].front().gamma, tables_[1].front().gamma);
    double hi = std::max(tables_[0].back().gamma, tables_[1].back().gamma), c = 0;
    bool found = false;
    if (candidate(lo) && budget.eval(x, &c) && c < feasible) {
      hi = lo;  // the unconstrained best is feasible
      found = true;
    } else {
      for (int it = 0; it < 40 && hi - lo > 1e-4 * hi; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (!candidate(mid) || !budget.eval(x, &c)) break;
        if (c < feasible) {
          hi = mid;
          found = true;
        } else {
          lo = mid;
        }
        ++r.iterations;
      }
      if (!found && candidate(hi) && budget.eval(x, &c)) found = c < feasible;
    }
    // Each DOF lowers its own level (the epsilon sum of the structured cost).
    double best = 0;
    if (found && candidate(hi) && budget.eval(x, &best)) {
      for (int i = 0; i < kDof && !budget.exhausted(); ++i) {
        const double floor = tables_[static_cast<std::size_t>(group_of(i))].front().gamma;
        double l = floor, h = hi;
        std::vector<double> keep = x;
        for (int it = 0; it < 12 && h - l > 1e-3 * h; ++it) {
          const double mid = 0.5 * (l + h);
          if (!put(i, mid)) {
            l = mid;
            continue;
          }
          double ci = 0;
          if (!budget.eval(x, &ci)) break;
          if (ci < feasible && ci <= best) {
            h = mid;
            best = ci;
            keep = x;
          } else {
            l = mid;
          }
        }
        x = keep;
      }
    }
  }
  // Polish: a coordinate pattern search from the best point (steps from 5 % of each range,
  // halved after a sweep without improvement, down to 1e-7 of it).
  if (!r.x.empty() && !budget.exhausted()) {
    std::vector<double> y = r.x, step(y.size());
    for (std::size_t d = 0; d < y.size(); ++d) step[d] = 0.05 * (bounds.hi[d] - bounds.lo[d]);
    double fy = r.cost;
    for (int sweep = 0; sweep < 200 && !budget.exhausted(); ++sweep) {
      bool improved = false;
      for (std::size_t d = 0; d < y.size() && !budget.exhausted(); ++d) {
        for (const double dir : {1.0, -1.0}) {
          std::vector<double> z = y;
          z[d] = std::clamp(y[d] + dir * step[d], bounds.lo[d], bounds.hi[d]);
          if (z[d] == y[d]) continue;
          double c = 0;
          if (!budget.eval(z, &c)) break;
          if (c < fy) {
            y = std::move(z);
            fy = c;
            improved = true;
            break;
          }
        }
      }
      if (improved) continue;
      bool fine = true;
      for (std::size_t d = 0; d < y.size(); ++d) {
        step[d] *= 0.5;
        fine = fine && step[d] < 1e-7 * (bounds.hi[d] - bounds.lo[d]);
      }
      if (fine) break;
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
      o.feasible_below = options.feasible_below;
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

#include "optimizer/solver.hpp"

#include <stdexcept>

#include "optimizer/kleinman.hpp"
#include "optimizer/pagmo_algorithms.hpp"
#include "optimizer/wolf_pack.hpp"

namespace uvms::opt {

std::unique_ptr<Algorithm> make_algorithm(config::OptAlgorithm a, const config::Scenario& s) {
  using A = config::OptAlgorithm;
  const auto& o = s.optimizer;
  PagmoParams pp;
  pp.pop_size = static_cast<std::size_t>(o.population);
  switch (a) {
    case A::kWolfPack: {
      WolfPackParams w;
      w.num_max = static_cast<std::size_t>(o.wolf_pack.num_max);
      w.n = static_cast<std::size_t>(o.wolf_pack.n);
      w.t_max = static_cast<std::size_t>(o.wolf_pack.t_max);
      w.k_max = static_cast<std::size_t>(o.wolf_pack.k_max);
      w.e_max = static_cast<std::size_t>(o.wolf_pack.e_max);
      w.alpha = o.wolf_pack.alpha;
      w.omega = o.wolf_pack.omega;
      w.s = o.wolf_pack.s;
      w.beta = o.wolf_pack.beta;
      return std::make_unique<WolfPack>(w);
    }
    case A::kGwo: return std::make_unique<PagmoAlgorithm>("gwo", pp);
    case A::kPso: return std::make_unique<PagmoAlgorithm>("pso", pp);
    case A::kGa: return std::make_unique<PagmoAlgorithm>("ga", pp);
    case A::kAco: return std::make_unique<PagmoAlgorithm>("aco", pp);
    case A::kKleinman: return std::make_unique<KleinmanAlgorithm>(s);
    case A::kReference:
      return std::make_unique<ReferenceAlgorithm>(
          s, 1.0 / s.controller.rate_hz, o.max_spectral_radius, o.compare.reference_starts,
          o.compare.reference_start_evals);
  }
  throw std::invalid_argument("unknown optimizer.algorithm");
}

std::uint64_t solve_seed(std::uint64_t scenario_seed, int instance, std::uint64_t period) {
  auto mix = [](std::uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  return mix(mix(mix(scenario_seed) ^ static_cast<std::uint64_t>(instance)) ^ period);
}

GainsSolver::GainsSolver(const model::Model& nominal, const config::Scenario& s, int instance)
    : GainsSolver(nominal, s, instance, s.optimizer.algorithm) {}

GainsSolver::GainsSolver(const model::Model& nominal, const config::Scenario& s, int instance,
                         config::OptAlgorithm algorithm)
    : scenario_(s),
      evaluator_(nominal, s),
      algorithm_(make_algorithm(algorithm, s)),
      instance_(instance) {}

SolveOptions GainsSolver::options(std::uint64_t period, const std::vector<double>* warm,
                                  const std::vector<std::vector<double>>& migrants,
                                  std::uint64_t max_evals, bool trace) const {
  SolveOptions o;
  o.max_evals = max_evals ? max_evals : static_cast<std::uint64_t>(scenario_.optimizer.max_evals);
  o.seed = solve_seed(config::vehicle_seed(scenario_), instance_, period);  // per vehicle
  o.trace = trace;
  if (warm != nullptr && !warm->empty()) o.starts.push_back(*warm);
  for (const auto& m : migrants) {
    if (m.size() == static_cast<std::size_t>(evaluator_.dim())) o.starts.push_back(m);
  }
  if (scenario_.optimizer.seed_start) o.starts.push_back(evaluator_.seed());
  o.feasible_below = evaluator_.infeasible_offset();
  return o;
}

Solution GainsSolver::solve(const Snapshot& snap, std::uint64_t period,
                            const std::vector<std::vector<double>>& migrants,
                            std::uint64_t max_evals, bool trace) {
  evaluator_.prepare(snap);
  const SolveOptions o = options(period, &last_, migrants, max_evals, trace);
  const CostFunction cost = [this](const double* x) { return evaluator_.cost(x); };
  SolveResult r = algorithm_->solve(cost, evaluator_.bounds(), o);
  Solution out;
  out.x = std::move(r.x);
  out.evals = r.evals;
  out.trace = std::move(r.trace);
  out.eval = evaluator_.evaluate(out.x.data());
  out.gains = evaluator_.gains(out.x.data());
  out.gains.seq = snap.state_seq + 1;  // newer snapshot, newer gains (seq 0: the defaults)
  ++solves_;
  out.gains.instance = static_cast<std::uint32_t>(instance_);
  out.gains.period = period;
  out.gains.state_seq = snap.state_seq;
  out.gains.cost = out.eval.cost;
  out.gains.seed_cost = evaluator_.cost(evaluator_.seed().data());
  out.gains.feasible = out.eval.feasible;
  last_ = out.x;
  return out;
}

}  // namespace uvms::opt

#include "lockstep/gains.hpp"

#include "lockstep/protocol.hpp"

#include <cmath>
#include <stdexcept>

namespace uvms::lockstep {

using control::law_traits;

GainsSchedule gains_schedule(const config::Scenario& s) {
  GainsSchedule g;
  const double dt = 1.0 / s.controller.rate_hz;
  g.period_steps = static_cast<std::uint64_t>(std::max(1.0, std::round(s.optimizer.period_s / dt)));
  g.delay_steps = static_cast<std::uint64_t>(s.gains.delay_steps);
  g.last_step = run_steps(s);
  if (gains_instances(s) > 0 && s.clock == config::Clock::kLockstep && g.delay_steps == 0) {
    // Period n is solved on state n P, whose reference the controller publishes at step n P.
    throw std::invalid_argument(
        "gains.delay_steps must be >= 1 with optimizer.instances > 0 in lockstep (got 0)");
  }
  return g;
}

int gains_instances(const config::Scenario& s) {
  return law_traits(s.controller.law).optimised ? config::islands_of(s, s.vehicle) : 0;
}

int optimizer_readers(const config::Scenario& s) {
  return law_traits(s.controller.law).optimised ? s.optimizer.instances : 0;
}

void GainsBook::add(const GainSet& g) { book_[g.period][g.instance] = g; }

int GainsBook::count(std::uint64_t period) const {
  const auto it = book_.find(period);
  return it == book_.end() ? 0 : static_cast<int>(it->second.size());
}

bool GainsBook::complete(std::uint64_t period) const { return count(period) >= instances_; }

bool better_lockstep(const GainSet& a, const GainSet& b) {
  if (a.feasible != b.feasible) return a.feasible;
  if (a.cost != b.cost) return a.cost < b.cost;
  return a.instance < b.instance;
}

std::optional<GainSet> GainsBook::select_period(std::uint64_t period) const {
  const auto it = book_.find(period);
  if (it == book_.end()) return std::nullopt;
  const GainSet* best = nullptr;
  for (const auto& [instance, g] : it->second) {
    if (g.feasible && std::isfinite(g.cost) && (!best || better_lockstep(g, *best))) best = &g;
  }
  if (!best) return std::nullopt;
  return *best;
}

std::optional<GainSet> GainsBook::take_period(std::uint64_t period) {
  auto g = select_period(period);
  forget_before(period + 1);
  return g;
}

std::optional<GainSet> GainsBook::take_newest() {
  const GainSet* best = nullptr;
  for (const auto& [period, by_instance] : book_) {
    for (const auto& [instance, g] : by_instance) {
      if (!g.feasible || !std::isfinite(g.cost)) continue;
      if (!best || g.state_seq > best->state_seq ||
          (g.state_seq == best->state_seq && better_lockstep(g, *best))) {
        best = &g;
      }
    }
  }
  std::optional<GainSet> out;
  if (best) out = *best;
  book_.clear();
  return out;
}

void GainsBook::forget_before(std::uint64_t period) {
  book_.erase(book_.begin(), book_.lower_bound(period));
}

bool switch_bandwidth(observer::Estimator& est, const GainSet& g,
                      const config::GainsSection& bounds) {
  if (control::check_gains(g, bounds)) return false;
  return est.set_bandwidth(g.lambda) == observer::NdoStatus::kOk;
}

int migrants_available(const GainsBook& book, std::uint64_t n, int instance) {
  if (n == 0) return 0;
  const auto* e = book.period(n - 1);
  int c = 0;
  if (e) {
    for (const auto& [i, g] : *e) c += static_cast<int>(i) != instance;
  }
  return c;
}

std::vector<std::vector<double>> migrants(const GainsBook& book, std::uint64_t n, int instance,
                                          const opt::Evaluator& evaluator) {
  std::vector<std::vector<double>> out;
  if (n == 0) return out;
  if (const auto* e = book.period(n - 1)) {
    for (const auto& [i, g] : *e) {
      if (static_cast<int>(i) != instance) out.push_back(evaluator.encode(g));
    }
  }
  return out;
}

}  // namespace uvms::lockstep

#pragma once
// The lockstep protocol's gains (DESIGN.md sections 3 and 10.3): which optimiser gains the
// controller and the observer use, and when, and what the optimiser instances solve on.
// One implementation serves the nodes and the in-process harness, so they always agree.
//
// Lockstep: period n is solved on the snapshot of state n P (P = optimizer.period_s / dt) and
// switched to at state n P + D (D = gains.delay_steps); the consumers wait for the messages of
// all k instances of that period and take the feasible one with the lowest (cost, instance);
// if none is feasible the current gains stay. Realtime: the feasible message with the newest
// state_seq, then the lowest cost, then the lowest instance, from the next step on.

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "config/scenario.hpp"
#include "controller/laws.hpp"
#include "observer/estimator.hpp"
#include "optimizer/evaluation.hpp"

namespace uvms::lockstep {

using control::GainSet;

/// The lockstep solve/switch timetable.
struct GainsSchedule {
  std::uint64_t period_steps = 100;  ///< P
  std::uint64_t delay_steps = 100;   ///< D
  std::uint64_t last_step = 0;       ///< steps of the run are 0 .. last_step - 1

  bool is_solve_step(std::uint64_t k) const { return k % period_steps == 0 && k + delay_steps < last_step; }
  std::uint64_t period_of_solve_step(std::uint64_t k) const { return k / period_steps; }
  /// The period whose gains switch in at step k, if any. None at the plant's last state
  /// (k = last_step, which the observer sees and the controller does not answer): its period
  /// is never solved.
  std::optional<std::uint64_t> period_switching_at(std::uint64_t k) const {
    if (k >= last_step || k < delay_steps || (k - delay_steps) % period_steps != 0) {
      return std::nullopt;
    }
    return (k - delay_steps) / period_steps;
  }
};

/// From the scenario: P = round(optimizer.period_s / dt) (>= 1), D, last step of duration_s.
GainsSchedule gains_schedule(const config::Scenario& s);

/// How many optimiser instances the consumers of this vehicle wait for: those solving for it
/// (config::islands_of: optimizer.instances without a fleet) when the law takes optimised
/// gains (proposed, ctc_ndo, ctc_hinf, ctc), else 0.
int gains_instances(const config::Scenario& s);

/// How many optimiser instances read each vehicle's states, references and estimates: all of
/// the pool's (every instance reads every vehicle's, also in a fleet) when the law takes
/// optimised gains, else 0. What the writers of those streams wait for before sample 0.
int optimizer_readers(const config::Scenario& s);

/// The gains messages received, by (period, instance).
class GainsBook {
 public:
  explicit GainsBook(int instances) : instances_(instances) {}
  /// Keeps g under (g.period, g.instance); a later message of the same pair replaces it.
  void add(const GainSet& g);
  /// Lockstep: every instance's message of period n is here.
  bool complete(std::uint64_t period) const;
  /// How many instances' messages of period n are here.
  int count(std::uint64_t period) const;
  /// Lockstep choice for period n among what is here (complete() or not).
  std::optional<GainSet> select_period(std::uint64_t period) const;
  /// Lockstep, at the switch of period n: select_period(n), then forget_before(n + 1).
  std::optional<GainSet> take_period(std::uint64_t period);
  /// Realtime choice among everything here; nullopt if nothing feasible. Clears the book.
  std::optional<GainSet> take_newest();
  /// The messages of period n by instance (nullptr if none).
  const std::map<std::uint32_t, GainSet>* period(std::uint64_t n) const {
    const auto it = book_.find(n);
    return it == book_.end() ? nullptr : &it->second;
  }
  /// Drops the periods before n (they can no longer switch in).
  void forget_before(std::uint64_t period);
  bool empty() const { return book_.empty(); }

 private:
  int instances_;
  std::map<std::uint64_t, std::map<std::uint32_t, GainSet>> book_;
};

/// The lockstep comparison: true if a is preferred to b (feasible first, then cost, instance).
bool better_lockstep(const GainSet& a, const GainSet& b);

/// The observer's rule for a gain set that switches in (its lambda): the controller's
/// validation first (control::check_gains against the scenario's bounds), so that both switch
/// to the same set or neither does, then the NDO's own limits. True if the bandwidth changed.
bool switch_bandwidth(observer::Estimator& est, const GainSet& g,
                      const config::GainsSection& bounds);

/// Lockstep migration for instance `instance` solving period n: the other instances'
/// solutions of period n - 1 in `book`, in instance order, encoded for its starts (none for
/// period 0).
std::vector<std::vector<double>> migrants(const GainsBook& book, std::uint64_t n, int instance,
                                          const opt::Evaluator& evaluator);

/// How many other instances' solutions of period n - 1 are in the book.
int migrants_available(const GainsBook& book, std::uint64_t n, int instance);

}  // namespace uvms::lockstep

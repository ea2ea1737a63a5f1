#pragma once
// The step protocol (DESIGN.md sections 3 and 10.3), as pure rules that the in-process harness
// (sim/simulation.hpp) and the nodes both drive, so that the two cannot drift apart. No DDS,
// no clock: the nodes own the waiting (how long, by wall clock or heartbeats); these rules own
// what is used once the wait is over.
//
// Step k:  state k -> command k, from estimate k-1 (none at k = 0) -> the plant applies
//          command k (or its safe command) -> estimate k from state k -> the plant steps.
//
// - Estimates: the controller answers state k with estimate k-1 (EstimateBook::for_state).
//   If it has not come (late, or refused at the node's edge), the last valid one while it is
//   younger than dds.liveness_timeout_s in states (for_state_realtime), in both clocks and in
//   the harness; then none: tau_c = 0 and the command says so (CommandStatus::no_estimate,
//   degraded). A non-finite estimate is treated as missing.
// - Commands: the lockstep plant steps with the command that answers the state it published
//   (match_command); older ones are stale, newer ones from the future. In realtime it steps with
//   the newest command (RealtimeCommands), and with its safe command once there is none or the
//   newest is older than plant.command_timeout_periods.
// - Safe command: a command the law could not compute (a non-finite input: LawOutput::valid
//   false, CommandStatus::invalid) is never applied; the plant applies its safe command
//   (apply_command).

#include <array>
#include <cstdint>
#include <optional>

#include "config/scenario.hpp"
#include "controller/laws.hpp"
#include "lockstep/gains.hpp"
#include "model/model.hpp"
#include "observer/estimator.hpp"
#include "plant/plant.hpp"

namespace uvms::lockstep {

using model::Vec12;

/// Steps of a run: the controller answers states 0 .. run_steps - 1, the plant publishes state
/// run_steps (t = duration_s) and stops. round(duration_s / plant.dt_s).
std::uint64_t run_steps(const config::Scenario& s);

/// The estimates the controller received (by the state they were computed from) and the rule
/// that picks the one for state k. Fixed storage: no allocation per step.
class EstimateBook {
 public:
  static constexpr std::uint64_t kSlots = 64;  ///< estimates kept, newest by state_seq

  /// Estimate `seq` (tau_c, q coordinates, N and N m). False (and counted) if a value is not
  /// finite: that estimate stays missing.
  bool put(std::uint64_t seq, const Vec12& tau_c);
  /// Estimate `seq` if it is here.
  const Vec12* find(std::uint64_t seq) const;
  /// Lockstep: estimate k - 1 for state k (nullptr at k = 0 or while it has not come).
  const Vec12* for_state(std::uint64_t k) const { return k == 0 ? nullptr : find(k - 1); }
  /// Realtime pick for state k.
  struct Pick {
    const Vec12* tau_c = nullptr;  ///< nullptr: none (tau_c = 0)
    bool late = false;             ///< estimate k-1 had not come (an older one, or none)
  };
  /// Estimate k - 1, else the newest older one at most max_age states back (and within the
  /// kSlots kept). At k = 0: none, not late.
  Pick for_state_realtime(std::uint64_t k, std::uint64_t max_age) const;
  /// Non-finite estimates refused by put().
  std::uint64_t rejected() const { return rejected_; }

 private:
  struct Slot {
    std::uint64_t seq = 0;
    Vec12 tau_c = Vec12::Zero();
    bool valid = false;
  };
  std::array<Slot, kSlots> slots_{};
  std::uint64_t rejected_ = 0;
};

/// What command k says about itself (the node maps it onto uvms/command's flag bits).
struct CommandStatus {
  bool saturated = false;    ///< eq. 39 clipped the law's torque
  bool no_estimate = false;  ///< the law takes the estimate and had none: tau_c = 0
  bool degraded = false;     ///< an input was missing (no_estimate)
  bool invalid = false;      ///< a non-finite input: the plant applies its safe command
};
/// The status of `out`, the law's answer to state k; `estimate_missing`: it had no estimate.
CommandStatus command_status(const control::LawOutput& out, bool uses_estimate,
                             bool estimate_missing, std::uint64_t k);

/// Lockstep: how a command answering `state_seq` relates to the state `expect` whose command
/// the plant waits for.
enum class CommandMatch { kAnswer, kStale, kFuture };
inline CommandMatch match_command(std::uint64_t state_seq, std::uint64_t expect) {
  if (state_seq < expect) return CommandMatch::kStale;
  return state_seq > expect ? CommandMatch::kFuture : CommandMatch::kAnswer;
}

/// The plant's use of a command: the torque (saturated and counted by the plant), or, for a
/// command the law could not compute, the safe command. kRejected: the plant refused the torque
/// (a non-finite value) and holds the previous one (plant::CommandStatus::kRejected).
enum class Applied { kCommand, kRejected, kSafe };
Applied apply_command(plant::Plant& plant, const Vec12& tau_body, bool valid);

/// Realtime: the newest command received and when the plant falls back to its safe command.
class RealtimeCommands {
 public:
  /// timeout_periods: plant.command_timeout_periods.
  explicit RealtimeCommands(std::uint64_t timeout_periods) : timeout_(timeout_periods) {}
  /// A command answering state_seq was received: true if it is the newest so far (to apply),
  /// false if an older one (stale).
  bool offer(std::uint64_t state_seq);
  /// At the step of state k: the safe command is due (no command yet, or the newest answers
  /// a state more than timeout_periods before k).
  bool stale_at(std::uint64_t k) const { return !any_ || k > newest_ + timeout_; }

 private:
  std::uint64_t timeout_;
  std::uint64_t newest_ = 0;
  bool any_ = false;
};

/// The observer's side of step k: estimate k from state k. The first state it sees starts the
/// NDO (estimate 0 = 0, bandwidths capped for the sensors' noise); each later one steps it with
/// the command of the step that ended there (State.tau_commanded: the NDO knows the command,
/// not the actuators' output), after the bandwidths switching in at that state, if any
/// (switch_bandwidth).
class ObserverStep {
 public:
  /// `nominal` must outlive this; dt: plant.dt_s.
  ObserverStep(const model::Model& nominal, const config::Scenario& s, double dt);

  struct Result {
    bool started = false;         ///< this state started the observer
    bool switched = false;        ///< the bandwidths changed before the step
    bool switch_refused = false;  ///< a switching set failed the checks: nothing changed
    observer::NdoStatus status = observer::NdoStatus::kOk;  ///< the step's (non-finite input)
  };
  Result on_state(const Vec12& q, const Vec12& dq, const Vec12& tau_commanded,
                  const GainSet* switching = nullptr);

  bool started() const { return est_.has_value(); }
  /// Valid once started().
  observer::Estimator& estimator() { return *est_; }
  const observer::Estimator& estimator() const { return *est_; }

 private:
  const model::Model& nominal_;
  const config::Scenario& s_;
  double dt_;
  Vec12 sigma_dq_;
  std::optional<observer::Estimator> est_;
};

}  // namespace uvms::lockstep

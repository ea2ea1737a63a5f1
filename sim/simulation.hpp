#pragma once
// The in-process lockstep harness (DESIGN.md section 3): the plant, observer, reference
// generator and control law stepped in one process without DDS, in the order the DDS graph
// runs them, so that a lockstep run over DDS and this harness produce the same numbers.
// It is also the public simulation API (run a scenario, step, read state).
//
// Step k:  state k -> reference k -> command k (from the estimate of state k-1; none at
//          k = 0) -> plant applies command k -> truth k -> observer steps to state k
//          (estimate k) -> [solve step: the optimiser instances solve on state, reference and
//          estimate k] -> plant integrates to k + 1. At a switch step the selected gains are
//          offered to the controller and the observer before they compute (lockstep/
//          gains.hpp).

#include <functional>
#include <memory>

#include "config/scenario.hpp"
#include "controller/controller.hpp"
#include "model/model.hpp"
#include "observer/estimator.hpp"
#include "optimizer/solver.hpp"
#include "plant/plant.hpp"

namespace uvms::sim {

using model::Vec12;

/// What one step produced (references stay valid until the next step).
struct StepView {
  std::uint64_t k = 0;
  const plant::StateSample* state = nullptr;      ///< state k as measured (uvms/state)
  const control::ReferenceSample* reference = nullptr;
  const control::LawOutput* command = nullptr;    ///< command k (tau_body saturated)
  const plant::TruthSample* truth = nullptr;      ///< truth k
  const Vec12* estimate = nullptr;                ///< estimate k (q coordinates)
  double ee_error = 0;                            ///< |FK(q_k) - path point| (m)
  const plant::StateSample* true_state = nullptr;  ///< the true state k (= state, sensors off)
};

/// The figures of a run (the keys of summary.json that the harness can compute).
struct RunSummary {
  std::uint64_t steps = 0;
  double sim_duration_s = 0;
  double ee_error_rms_m = 0;
  double ee_error_final_m = 0;
  double ee_error_max_m = 0;
  double ee_error_max_after_step_m = 0;  ///< from the first disturbance step on
  Vec12 tau_max_abs = Vec12::Zero();
  std::uint64_t tau_limit_violations = 0;
  std::uint64_t saturated_steps = 0;
  double hinf_share_p50 = 0, hinf_share_p99 = 0, hinf_share_max = 0;  ///< LawOutput::hinf_share
  std::uint64_t invalid_commands = 0;
  Vec12 estimate_error_rms = Vec12::Zero();
  double static_torque_margin_min = 1;
  int static_torque_margin_joint = 0;
  double gamma = 0;  ///< of the gains in use
  std::uint64_t gains_updates = 0;     ///< optimiser gain sets switched to
  std::uint64_t optimizer_solves = 0;  ///< in-process optimiser solves (all instances)
  std::uint64_t optimizer_evals = 0;
};

/// Owns everything one run needs. Not copyable (the parts reference the models).
class Simulation {
 public:
  /// Loads the true parameters from the scenario's model file.
  explicit Simulation(const config::Scenario& scenario);
  /// With given true parameters (tests); the nominal model follows the scenario.
  Simulation(const config::Scenario& scenario, const model::ModelParams& truth);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// True once the plant reached duration_s.
  bool done() const;
  /// One period; see the file comment.
  const StepView& step();
  /// Steps until done(); on_step (optional) sees every step.
  void run(const std::function<void(const StepView&)>& on_step = {});

  RunSummary summary() const;
  const config::Scenario& scenario() const;
  const plant::Plant& plant() const;
  /// The controller and observer exist from the first step on (they start from state 0).
  const control::Controller& controller() const;
  const observer::Estimator& observer() const;
  double dt() const;

 private:
  struct Parts;
  std::unique_ptr<Parts> p_;
};

}  // namespace uvms::sim

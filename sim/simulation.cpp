#include "sim/simulation.hpp"

#include <cmath>
#include <optional>
#include <stdexcept>

#include "lockstep/gains.hpp"
#include "lockstep/protocol.hpp"
#include "lockstep/snapshot.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "plant/disturbance.hpp"

namespace uvms::sim {

struct Simulation::Parts {
  Parts(const config::Scenario& s, const model::ModelParams& truth_params)
      : scenario(s),
        truth(truth_params),
        nominal(model::nominal_params(truth_params, s)),
        options(plant::plant_options(s)),
        plant(truth, nominal, options,
              s.disturbance.enabled
                  ? plant::Disturbance(s.disturbance, config::vehicle_seed(s), options.dt_ns)
                  : plant::Disturbance::none(options.dt_ns),
              plant::initial_state(config::initial_of(s))),
        dt(static_cast<double>(options.dt_ns) * 1e-9),
        schedule(lockstep::gains_schedule(s)),
        book(lockstep::gains_instances(s)),
        migration(lockstep::gains_instances(s)),
        snapshots(s, schedule, true),
        observer(nominal, scenario, dt),
        uses_estimate(control::law_traits(s.controller.law).uses_estimate),
        duration_steps(lockstep::run_steps(s)),
        estimate_max_age(static_cast<std::uint64_t>(std::llround(s.dds.liveness_timeout_s / dt))) {
    // The optimiser instances, as uvms-optimizer runs them (lockstep, one solve per period).
    for (int j = 0; j < lockstep::gains_instances(s); ++j) solvers.emplace_back(nominal, s, j);
  }

  config::Scenario scenario;
  model::Model truth;
  model::Model nominal;
  plant::PlantOptions options;
  plant::Plant plant;
  double dt;
  std::optional<control::Controller> controller;  // from state 0, as the node
  lockstep::GainsSchedule schedule;
  lockstep::GainsBook book;       // the consumers' (controller and observer)
  lockstep::GainsBook migration;  // the optimiser instances' (uvms/gains as they read it)
  lockstep::SnapshotAssembler snapshots;
  lockstep::ObserverStep observer;  // from state 0, as the node
  bool uses_estimate;
  std::uint64_t duration_steps;
  std::vector<opt::GainsSolver> solvers;
  std::uint64_t solves = 0, solve_evals = 0;

  plant::StateSample state;       // state k as measured, kept for the view (the plant moves on)
  plant::StateSample true_state;  // the true state k
  plant::TruthSample truth_k;
  lockstep::EstimateBook estimates;  // the controller's (uvms/estimate as it reads it)
  std::uint64_t estimate_max_age = 0;  // dds.liveness_timeout_s in states
  Vec12 estimate = Vec12::Zero();     // estimate k, for the view
  StepView view;

  // Statistics the controller does not keep.
  std::uint64_t estimate_n = 0;
  Vec12 estimate_sq = Vec12::Zero();
};

Simulation::Simulation(const config::Scenario& scenario)
    : Simulation(scenario, model::load_model_params(scenario)) {}

Simulation::Simulation(const config::Scenario& scenario, const model::ModelParams& truth)
    : p_(std::make_unique<Parts>(scenario, truth)) {}

Simulation::~Simulation() = default;

bool Simulation::done() const { return p_->plant.k() >= p_->duration_steps; }

const StepView& Simulation::step() {
  Parts& s = *p_;
  // What the sensors read (uvms/state); the exact state with sensors off.
  const plant::StateSample& st = s.plant.measured();
  const std::uint64_t k = st.k;
  if (k == 0) s.controller.emplace(s.nominal, s.scenario, st.q, s.dt);
  // Gains of period n switch in at step n P + D (controller and observer, DESIGN.md section 3).
  std::optional<control::GainSet> switching;
  if (!s.solvers.empty()) {
    if (const auto n = s.schedule.period_switching_at(k)) {
      switching = s.book.take_period(*n);
      if (switching) s.controller->offer_gains(*switching, k);
    }
  }
  // Controller on state k, with estimate k-1; the plant applies command k (lockstep/protocol).
  // Without estimate k-1 (the NDO's was not finite), the last valid one while it is younger
  // than dds.liveness_timeout_s, then none: the controller node's rule (lockstep/protocol.hpp).
  const Vec12* tau_c =
      s.uses_estimate ? s.estimates.for_state_realtime(k, s.estimate_max_age).tau_c : nullptr;
  const control::LawOutput& cmd = s.controller->step(k, st.q, st.dq, tau_c, st.ee_position);
  lockstep::apply_command(s.plant, cmd.tau_body, cmd.valid);
  const plant::TruthSample& truth = s.plant.truth();

  // Observer on state k (in parallel with the controller in the DDS graph).
  s.observer.on_state(st.q, st.dq, st.tau_commanded, switching ? &*switching : nullptr);
  s.estimate = s.observer.estimator().estimate();
  s.estimates.put(k, s.estimate);

  // The optimiser solves period n on the snapshot of state n P (state, reference, estimate k);
  // instance j migrates the other instances' solutions of period n - 1.
  if (!s.solvers.empty()) {
    const auto& ref = s.controller->reference();
    s.snapshots.add_state(k, st.t_ns, st.q, st.dq);
    s.snapshots.add_reference(k, ref.q_d, ref.dq_d, ref.ddq_d);
    s.snapshots.add_estimate(k, s.estimate);
    if (const auto snap = s.snapshots.take()) {
      const std::uint64_t n = s.schedule.period_of_solve_step(k);
      std::vector<opt::Solution> now;
      for (std::size_t j = 0; j < s.solvers.size(); ++j) {
        const auto migrants = lockstep::migrants(s.migration, n, static_cast<int>(j),
                                                 s.solvers[j].evaluator());
        now.push_back(s.solvers[j].solve(*snap, n, migrants));
        ++s.solves;
        s.solve_evals += now.back().evals;
      }
      s.migration.forget_before(n);
      for (const auto& sol : now) {
        s.book.add(sol.gains);
        s.migration.add(sol.gains);
      }
      s.snapshots.solved(k);
    }
  }

  const Vec12 de = s.estimate - truth.tau_lumped;
  s.estimate_sq += de.cwiseProduct(de);
  ++s.estimate_n;

  s.state = st;
  s.true_state = s.plant.state();
  s.truth_k = truth;
  s.view = StepView{k, &s.state, &s.controller->reference(), &cmd, &s.truth_k, &s.estimate,
                    s.controller->stats().ee_last, &s.true_state};
  s.plant.step();
  return s.view;
}

void Simulation::run(const std::function<void(const StepView&)>& on_step) {
  while (!done()) {
    const StepView& v = step();
    if (on_step) on_step(v);
  }
}

RunSummary Simulation::summary() const {
  const Parts& s = *p_;
  RunSummary r;
  r.steps = s.plant.k();
  r.sim_duration_s = static_cast<double>(r.steps) * s.dt;
  const double n = static_cast<double>(std::max<std::uint64_t>(1, s.estimate_n));
  if (s.controller) {
    const auto& c = s.controller->stats();
    r.ee_error_rms_m = c.ee_rms();
    r.ee_error_final_m = c.ee_last;
    r.ee_error_max_m = c.ee_max;
    r.ee_error_max_after_step_m = c.ee_max_after_step;
    r.saturated_steps = c.saturated_steps;
    r.hinf_share_p50 = c.share_quantile(0.5);
    r.hinf_share_p99 = c.share_quantile(0.99);
    r.hinf_share_max = c.share_max;
    r.invalid_commands = c.invalid_steps;
    r.static_torque_margin_min = s.controller->generator().stats().min_static_torque_margin;
    r.static_torque_margin_joint = s.controller->generator().stats().min_margin_joint;
    r.gamma = s.controller->law().gains().gamma;
    r.gains_updates = c.gains_updates;
  }
  r.tau_max_abs = s.plant.counters().tau_max_abs;
  r.tau_limit_violations = s.plant.counters().tau_limit_violations;
  r.estimate_error_rms = (s.estimate_sq / n).cwiseSqrt();
  r.optimizer_solves = s.solves;
  r.optimizer_evals = s.solve_evals;
  return r;
}

const config::Scenario& Simulation::scenario() const { return p_->scenario; }
const plant::Plant& Simulation::plant() const { return p_->plant; }
const control::Controller& Simulation::controller() const {
  if (!p_->controller) throw std::logic_error("Simulation::controller(): no step yet");
  return *p_->controller;
}
const observer::Estimator& Simulation::observer() const {
  if (!p_->observer.started()) throw std::logic_error("Simulation::observer(): no step yet");
  return p_->observer.estimator();
}
double Simulation::dt() const { return p_->dt; }

}  // namespace uvms::sim

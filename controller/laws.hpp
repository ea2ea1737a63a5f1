#pragma once
// The control laws of DESIGN.md section 6 as one pure computation per control period:
// (nominal model, gains, state, reference, estimate) -> saturated body-frame command.
// No DDS, no clock, no allocation in compute().

#include <Eigen/Core>
#include <optional>
#include <string>

#include "config/control_section.hpp"
#include "config/plant_section.hpp"
#include "model/model.hpp"

namespace uvms::control {

using model::Vec12;
using Mat12x2 = Eigen::Matrix<double, 12, 2>;

/// One complete gain set: what uvms/gains carries, in the library's own types.
/// Per DOF i: CTC gains p_i (1/s^2), v_i (1/s); the LMI blocks X_i = [x11 x12; x12 x22]
/// and W_i = [w1 w2], hence the H-infinity feedback K_i = W_i X_i^-1 (u_i = K_i [e_i; de_i]);
/// the observer bandwidth lambda_i (1/s).
struct GainSet {
  Vec12 p = Vec12::Ones();
  Vec12 v = Vec12::Ones();
  Vec12 x11 = Vec12::Ones();
  Vec12 x12 = Vec12::Zero();
  Vec12 x22 = Vec12::Ones();
  Vec12 w1 = Vec12::Zero();
  Vec12 w2 = Vec12::Zero();
  Vec12 lambda = Vec12::Constant(20.0);
  double gamma = 0;
  std::uint64_t seq = 0;       ///< 0: the scenario's defaults
  std::uint32_t instance = 0;  ///< optimiser instance
  std::uint64_t period = 0;    ///< lockstep solve period it belongs to
  std::uint64_t state_seq = 0; ///< the state the solve started from
  double cost = 0;             ///< the evaluation function's value
  double seed_cost = 0;        ///< the feasible seed's value on the same snapshot
  bool feasible = true;        ///< every constraint held at the solve's snapshot
  Mat12x2 K = Mat12x2::Zero(); ///< derived by derive_feedback()
};

/// K_i = W_i X_i^-1 for every DOF; false (K untouched) if some X_i is not positive definite.
bool derive_feedback(GainSet& g);

/// Why a gain set must be rejected, or nullopt if acceptable: every value finite, within
/// the bounds of the `gains` section (the optimiser's search box), X_i positive definite.
std::optional<std::string> check_gains(const GainSet& g, const config::GainsSection& bounds);

/// Which terms a law uses.
struct LawTraits {
  bool model_based;       ///< computed torque (M, H of the nominal model)
  bool uses_estimate;     ///< subtracts the NDO's tau_c
  bool uses_hinf;         ///< adds M u, u = K x
  bool optimised;         ///< takes P, V, X, W from the online optimiser
};
LawTraits law_traits(config::ControlLaw law);

/// What one period needs. All in the paper's q coordinates.
struct LawInput {
  Vec12 q = Vec12::Zero(), dq = Vec12::Zero();
  Vec12 q_d = Vec12::Zero(), dq_d = Vec12::Zero(), ddq_d = Vec12::Zero();
  Vec12 tau_c = Vec12::Zero();  ///< NDO estimate (q coordinates); ignored if !have_estimate
  bool have_estimate = false;
};

struct LawOutput {
  Vec12 tau_body = Vec12::Zero();        ///< saturated command: body wrench + joint torques
  Vec12 tau_body_unsat = Vec12::Zero();  ///< before saturation
  Vec12 tau_q = Vec12::Zero();           ///< the law's torque in q coordinates (unsaturated)
  Vec12 e = Vec12::Zero(), de = Vec12::Zero();  ///< q - q_d (yaw wrapped), dq - dq_d
  bool saturated = false;                ///< some |tau_body_unsat_i| exceeded eq. 39
  /// |M u| / (|M u| + |M (-P e - V de)|) (q coordinates, Euclidean norms): the H-infinity
  /// term's share of the feedback torque, in [0, 1]; 0 for laws without u (and when both
  /// terms vanish). The plain ratio |M u| / |M(-P e - V de)| blows up where the CTC feedback
  /// passes near 0.
  double hinf_share = 0;
  bool valid = false;                    ///< false: a non-finite input; tau_body is zero thrust
};

/// e = q - q_d with the yaw error wrapped to (-pi, pi].
Vec12 tracking_error(const Vec12& q, const Vec12& q_d);

/// The controller's computation for one law. Holds the nominal model's workspace and the
/// PID's incremental state; compute() allocates nothing.
class ControlLaw {
 public:
  /// terms: which terms of H the computed torque compensates (tests switch some off).
  ControlLaw(const model::Model& nominal, config::ControlLaw law,
             const config::ControllerSection& controller, const config::PlantSection& plant,
             const model::Terms& terms = model::Terms{});

  config::ControlLaw law() const { return law_; }
  const LawTraits& traits() const { return traits_; }
  /// Gains in use (with K derived). Call with an accepted set only.
  void set_gains(const GainSet& g) { gains_ = g; }
  const GainSet& gains() const { return gains_; }

  /// One control period (dt in s, for the PID).
  const LawOutput& compute(const LawInput& in, double dt);

 private:
  const model::Model& model_;
  model::Data data_;
  config::ControlLaw law_;
  LawTraits traits_;
  model::Terms terms_;
  config::ControllerSection cfg_;
  Vec12 tau_max_;
  GainSet gains_;
  LawOutput out_;
  // Incremental PID state (velocity form): last output in q coordinates and last errors.
  Vec12 pid_u_ = Vec12::Zero(), pid_e1_ = Vec12::Zero(), pid_e2_ = Vec12::Zero();
  bool pid_started_ = false;
};

}  // namespace uvms::control

#pragma once
// The evaluation function of DESIGN.md section 7 (paper eq. 37 with constraints 19, 21, 22):
// a pure function of a snapshot of the loop and a candidate gain vector, allocation-free.
//
// Decision vector (kDim = 84 doubles), per DOF i at x[7 i .. 7 i + 6]:
//   p_i (1/s^2), v_i (1/s)            CTC gains, A_i = [0 1; -p_i -v_i]
//   l11, l21, l22                     Cholesky factor of the LMI block X_i = L L^T (l11, l22 > 0)
//   w1, w2                            W_i (1x2), so K_i = W_i X_i^-1
// The observer bandwidth is not searched: the cost does not depend on it, and DESIGN.md section 5
// fixes it as the largest value within its bounds meeting (22) and the discrete condition, so
// it is computed once per snapshot (Evaluator::prepare) and published with the solution.
//
// Cost: gamma^2 (max over DOFs) when every constraint holds, else offset + graded violation:
//  (19) per DOF, with S = [X; W] and R = -(A X + X A' + b W + W' b' + S' S) (the Schur
//       complement of the -I3 block), Phi < 0 iff R > 0 and the smallest gamma^2 of the LMI is
//       (R^-1)_22 = R_11 / det R (closed form, no SDP). Violation: the positive part of
//       -lambda_min(R), zero exactly on the feasible side (same sign as lambda_max(Phi)).
//       Laws with u = 0 (ctc_ndo, ctc): K = 0 and gamma^2 = F(p, v), the squared H-infinity norm
//       of (sI - A)^-1 b; X, W are ignored.
//  (21) the running law's torque (eq. 17; without M u for u = 0 laws, without tau_c for
//       tau_c = 0 laws) mapped to the body frame, tau_body = T^-T tau_q, within the eq. 39
//       limits at horizon_points points t = 0 .. horizon_s, with M, H, tau_c and ddq_d frozen at
//       the snapshot and each DOF's error [e; de] propagated by exp((A + b K) t):
//       tau_q(t) = M (ddq_d + a(t)) + H - tau_c, a_i = (-p_i + K_i1) e_i + (-v_i + K_i2) de_i.
//       Violation: the sum over points and DOFs of the relative excess max(0, |tau|/tau_max - 1).
//  (22) and the discrete observer condition: at the snapshot's bandwidth (candidate-independent).
//  Sampled loop: per DOF, the zero-order-hold loop of e'' = a at the control period dt,
//       Phi_d = [1 dt; 0 1] + [dt^2/2; dt] [-p + K1, -v + K2], spectral radius <= max_spectral_radius.
// The offset is 1 for the H-infinity laws (a feasible gamma^2 is < 1 there) and
// max(1, F(p_min, v_min)) for the u = 0 laws, so that every feasible point beats every
// infeasible one. (20) is not enforced; report20() gives its two sides.

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "config/scenario.hpp"
#include "controller/laws.hpp"
#include "model/model.hpp"
#include "observer/ndo.hpp"
#include "optimizer/problem.hpp"

namespace uvms::opt {

using model::Mat12;
using model::Vec12;

inline constexpr int kDof = 12;
inline constexpr int kPerDof = 7;
inline constexpr int kDim = kDof * kPerDof;

/// What the optimiser sees of the loop at one instant (q coordinates).
struct Snapshot {
  std::uint64_t state_seq = 0;
  std::int64_t t_ns = 0;
  Vec12 q = Vec12::Zero(), dq = Vec12::Zero();
  Vec12 q_d = Vec12::Zero(), dq_d = Vec12::Zero(), ddq_d = Vec12::Zero();
  Vec12 tau_c = Vec12::Zero();  ///< the NDO estimate in use
  config::ControlLaw law = config::ControlLaw::kProposed;
};

/// One evaluation, term by term.
struct Evaluation {
  double cost = 0;
  double gamma2 = 0;           ///< max over DOFs (meaningful where lmi_excess = 0)
  bool feasible = false;
  double lmi_excess = 0;       ///< (19)
  double torque_excess = 0;    ///< (21)
  double stability_excess = 0; ///< sampled loop
  double observer_excess = 0;  ///< (22) and the discrete condition
  double torque_ratio_max = 0; ///< max |tau_body| / tau_max over the horizon
  double spectral_radius_max = 0;
  Vec12 tau_now = Vec12::Zero();  ///< the law's unsaturated body torque at t = 0 of the horizon
};

/// Both sides of constraint (20), gamma^2 w_max^2 <= ||sigma||, at the snapshot (reported).
struct Report20 {
  double lhs = 0;  ///< gamma^2 w_max^2, w_max^2 = ||M^-1|| 2 kappa lambda_max(M) ||X_o||^2 / (pi0 lambda_min(X_o))
  double rhs = 0;  ///< ||sigma|| = ||[x; u]|| at the snapshot
  bool holds() const { return lhs <= rhs; }
};

/// Per-DOF closed form of (19): the smallest gamma^2 for (p, v, X = L L', W), or +inf with
/// *excess = -lambda_min(R) > 0 when Phi is not negative definite. K receives W X^-1.
double dof_gamma2(double p, double v, double l11, double l21, double l22, double w1, double w2,
                  double* excess, double* k1, double* k2);

/// Spectral radius of the sampled loop of one DOF (see the file comment).
double sampled_spectral_radius(double ke, double kde, double dt);

/// exp(A t) for A = [0 1; a21 a22] (closed form).
Eigen::Matrix2d expm_companion(double a21, double a22, double t);

class Evaluator {
 public:
  /// nominal must outlive the evaluator. The observer's Mbar comes from the scenario's initial
  /// state (the observer's state 0). Throws std::invalid_argument on an unusable scenario.
  Evaluator(const model::Model& nominal, const config::Scenario& s);

  /// Freezes a snapshot: M, H, T and everything candidate-independent. No allocation.
  void prepare(const Snapshot& snap);
  const Snapshot& snapshot() const { return snap_; }

  /// The cost of candidate x (kDim doubles). No allocation.
  double cost(const double* x) { return evaluate(x).cost; }
  Evaluation evaluate(const double* x);

  /// The gain set of x (K derived, lambda = the snapshot's bandwidth, gamma = sqrt(gamma2)).
  control::GainSet gains(const double* x);
  /// x of a gain set (X_i -> Cholesky factor), clamped into the bounds.
  std::vector<double> encode(const control::GainSet& g) const;
  /// The search box from the `gains` section.
  const Bounds& bounds() const { return bounds_; }
  /// The feasible seed: the Riccati design at the default gains (controller/gains.hpp),
  /// pulled inside the LMI boundary, encoded.
  const std::vector<double>& seed() const { return seed_; }
  /// The observer bandwidth rule at the prepared snapshot.
  const observer::BandwidthLimit& bandwidth() const { return bandwidth_; }
  Report20 report20(const double* x);
  const control::LawTraits& traits() const { return traits_; }
  double dt() const { return dt_; }

 private:
  const model::Model& model_;
  model::Data data_;
  config::Scenario scenario_;
  control::LawTraits traits_{};
  Snapshot snap_;
  double dt_ = 1e-3;
  double rho_max_ = 0.99;
  double infeasible_offset_ = 1.0;
  int points_ = 20;
  double h_ = 0.0;  // spacing of the horizon points (s)
  Vec12 tau_max_;
  Vec12 mbar_diag_;
  Mat12 bm_;        // T^-T M
  Vec12 b0_;        // T^-T (M ddq_d + H - tau_c)
  Vec12 e_, de_;
  Eigen::Matrix<double, 12, Eigen::Dynamic> acc_;  // allocated once (points_ columns)
  Eigen::Matrix<double, 12, Eigen::Dynamic> tau_;
  observer::InertiaRate rate_;
  observer::BandwidthLimit bandwidth_;
  double observer_excess_ = 0;
  Bounds bounds_;
  std::vector<double> seed_;
};

}  // namespace uvms::opt

#include "optimizer/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "controller/gains.hpp"
#include "controller/riccati.hpp"
#include "plant/plant.hpp"

namespace uvms::opt {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A non-finite term (an exploding candidate) counts as this much violation.
constexpr double kHugeExcess = 1e6;

double finite_or_huge(double v) { return std::isfinite(v) ? v : kHugeExcess; }

}  // namespace

double dof_gamma2(double p, double v, double l11, double l21, double l22, double w1, double w2,
                  double* excess, double* k1, double* k2) {
  const double x11 = l11 * l11, x12 = l11 * l21, x22 = l21 * l21 + l22 * l22;
  // A X = [x12, x22; -p x11 - v x12, -p x12 - v x22]; Q = A X + X A' + b W + W' b'.
  const double ax21 = -p * x11 - v * x12, ax22 = -p * x12 - v * x22;
  const double q11 = 2.0 * x12;
  const double q12 = x22 + ax21 + w1;
  const double q22 = 2.0 * ax22 + 2.0 * w2;
  // S' S = X X + W' W.
  const double s11 = x11 * x11 + x12 * x12 + w1 * w1;
  const double s12 = x11 * x12 + x12 * x22 + w1 * w2;
  const double s22 = x12 * x12 + x22 * x22 + w2 * w2;
  const double r11 = -(q11 + s11), r12 = -(q12 + s12), r22 = -(q22 + s22);
  const double det_x = x11 * x22 - x12 * x12;
  *k1 = (w1 * x22 - w2 * x12) / det_x;
  *k2 = (w2 * x11 - w1 * x12) / det_x;
  const double det_r = r11 * r22 - r12 * r12;
  if (r11 > 0 && det_r > 0) {
    *excess = 0;
    return r11 / det_r;
  }
  const double half_tr = 0.5 * (r11 + r22);
  const double rad = std::sqrt(0.25 * (r11 - r22) * (r11 - r22) + r12 * r12);
  // lambda_min(R) <= 0 here; at exactly 0 count a tiny excess so that the point stays infeasible.
  *excess = std::max(rad - half_tr, std::numeric_limits<double>::min());
  return kInf;
}

double sampled_spectral_radius(double ke, double kde, double dt) {
  const double h2 = 0.5 * dt * dt;
  const double a11 = 1.0 + h2 * ke, a12 = dt + h2 * kde, a21 = dt * ke, a22 = 1.0 + dt * kde;
  const double half_tr = 0.5 * (a11 + a22), det = a11 * a22 - a12 * a21;
  const double disc = half_tr * half_tr - det;
  if (disc >= 0) {
    const double r = std::sqrt(disc);
    return std::max(std::abs(half_tr + r), std::abs(half_tr - r));
  }
  return std::sqrt(det);
}

Eigen::Matrix2d expm_companion(double a21, double a22, double t) {
  // Eigenvalues mu +- delta, mu = a22 / 2, delta^2 = mu^2 + a21:
  // exp(A t) = e^(mu t) [c I + s (A - mu I)], c = cosh(delta t), s = sinh(delta t) / delta.
  const double mu = 0.5 * a22;
  const double d2 = mu * mu + a21;
  const double x = d2 * t * t;
  double c, s;
  if (std::abs(x) < 1e-8) {
    c = 1.0 + 0.5 * x;
    s = t * (1.0 + x / 6.0);
  } else if (d2 > 0) {
    const double d = std::sqrt(d2);
    c = std::cosh(d * t);
    s = std::sinh(d * t) / d;
  } else {
    const double w = std::sqrt(-d2);
    c = std::cos(w * t);
    s = std::sin(w * t) / w;
  }
  const double g = std::exp(mu * t);
  Eigen::Matrix2d E;
  E << g * (c - s * mu), g * s, g * s * a21, g * (c + s * (a22 - mu));
  return E;
}

Evaluator::Evaluator(const model::Model& nominal, const config::Scenario& s)
    : model_(nominal), data_(nominal), scenario_(s) {
  const auto& o = s.optimizer;
  dt_ = 1.0 / s.controller.rate_hz;
  rho_max_ = o.max_spectral_radius;
  points_ = o.horizon_points;
  h_ = points_ > 1 ? o.horizon_s / (points_ - 1) : 0.0;
  for (int i = 0; i < 12; ++i) tau_max_(i) = s.plant.tau_max[static_cast<std::size_t>(i)];

  // The observer's Mbar: M_q at its state 0, the scenario's initial state.
  const plant::InitialState init = plant::initial_state(s.initial);
  Vec12 q0;
  q0.head<3>() = init.p;
  q0.segment<3>(3) = model::euler_from_quaternion(init.quat);
  q0.tail<6>() = init.q_m;
  model::dynamics_q(model_, data_, q0, Vec12::Zero());
  mbar_diag_ = data_.M_q.diagonal();

  const auto& g = s.gains;
  bounds_.lo.resize(kDim);
  bounds_.hi.resize(kDim);
  for (int i = 0; i < kDof; ++i) {
    const double lo[kPerDof] = {g.p_min, g.v_min, g.chol_diag_min, -g.chol_off_max,
                                g.chol_diag_min, -g.w_max, -g.w_max};
    const double hi[kPerDof] = {g.p_max, g.v_max, g.chol_diag_max, g.chol_off_max,
                                g.chol_diag_max, g.w_max, g.w_max};
    for (int j = 0; j < kPerDof; ++j) {
      bounds_.lo[static_cast<std::size_t>(kPerDof * i + j)] = lo[j];
      bounds_.hi[static_cast<std::size_t>(kPerDof * i + j)] = hi[j];
    }
  }
  for (std::size_t d = 0; d < bounds_.dim(); ++d) {
    if (!(bounds_.lo[d] < bounds_.hi[d])) {
      throw std::invalid_argument(
          "gains: every search bound needs min < max (check p_, v_, chol_, w_max, lambda_)");
    }
  }
  seed_ = encode(control::default_gains(g));
  prepare(Snapshot{.q = q0});
}

void Evaluator::prepare(const Snapshot& snap) {
  snap_ = snap;
  traits_ = control::law_traits(snap.law);
  infeasible_offset_ =
      traits_.uses_hinf
          ? 1.0
          : std::max(1.0, control::open_loop_hinf_norm_sq(scenario_.gains.p_min,
                                                          scenario_.gains.v_min));

  observer::inertia_rate(model_, data_, snap.q, snap.dq, rate_);
  const observer::BandwidthBounds bb = observer::bandwidth_bounds(scenario_.gains);
  bandwidth_ = observer::limit_bandwidth(Vec12::Constant(bb.max), bb, rate_, mbar_diag_, dt_,
                                         scenario_.observer);
  observer_excess_ = 0;
  if (traits_.uses_estimate) {
    observer_excess_ = std::max(0.0, -bandwidth_.report.margin22) +
                       std::max(0.0, -bandwidth_.report.discrete_margin);
  }

  model::dynamics_q(model_, data_, snap.q, snap.dq);
  Vec12 c0 = data_.M_q * snap.ddq_d + data_.H_q;
  if (traits_.uses_estimate) c0 -= snap.tau_c;
  const Eigen::PartialPivLU<Mat12> lu(data_.T.transpose());
  bm_ = lu.solve(data_.M_q);
  b0_ = lu.solve(c0);
  e_ = control::tracking_error(snap.q, snap.q_d);
  de_ = snap.dq - snap.dq_d;
}

Evaluation Evaluator::evaluate(const double* x) {
  Evaluation ev;
  double gamma2 = 0;
  std::array<double, kDof> ke{}, kde{}, xe{}, xd{};
  std::array<Eigen::Matrix2d, kDof> phi;
  for (int i = 0; i < kDof; ++i) {
    const double* c = x + kPerDof * i;
    const double p = c[0], v = c[1];
    double k1 = 0, k2 = 0;
    if (traits_.uses_hinf) {
      double excess = 0;
      const double g2 = dof_gamma2(p, v, c[2], c[3], c[4], c[5], c[6], &excess, &k1, &k2);
      ev.lmi_excess += finite_or_huge(excess);
      if (excess == 0) gamma2 = std::max(gamma2, g2);
    } else {
      gamma2 = std::max(gamma2, control::open_loop_hinf_norm_sq(p, v));
    }
    const auto k = static_cast<std::size_t>(i);
    ke[k] = -p + k1;
    kde[k] = -v + k2;
    const double rho = sampled_spectral_radius(ke[k], kde[k], dt_);
    ev.spectral_radius_max = std::max(ev.spectral_radius_max, rho);
    ev.stability_excess += finite_or_huge(std::max(0.0, rho - rho_max_));
    phi[k] = expm_companion(ke[k], kde[k], h_);
    xe[k] = e_(i);
    xd[k] = de_(i);
  }
  // (21) on the frozen horizon.
  Vec12 acc, tau;
  for (int n = 0; n < points_; ++n) {
    for (int i = 0; i < kDof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      acc(i) = ke[k] * xe[k] + kde[k] * xd[k];
    }
    tau.noalias() = bm_ * acc;
    tau += b0_;
    if (n == 0) ev.tau_now = tau;
    for (int i = 0; i < kDof; ++i) {
      const double r = std::abs(tau(i)) / tau_max_(i);
      ev.torque_ratio_max = std::max(ev.torque_ratio_max, finite_or_huge(r));
      ev.torque_excess += finite_or_huge(std::max(0.0, r - 1.0));
    }
    for (int i = 0; i < kDof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double a = phi[k](0, 0) * xe[k] + phi[k](0, 1) * xd[k];
      xd[k] = phi[k](1, 0) * xe[k] + phi[k](1, 1) * xd[k];
      xe[k] = a;
    }
  }
  ev.observer_excess = observer_excess_;
  ev.gamma2 = gamma2;
  const double violation =
      ev.lmi_excess + ev.torque_excess + ev.stability_excess + ev.observer_excess;
  ev.feasible = violation == 0 && std::isfinite(gamma2);
  ev.cost = ev.feasible ? gamma2 : infeasible_offset_ + std::min(violation, 1e12);
  return ev;
}

control::GainSet Evaluator::gains(const double* x) {
  control::GainSet g;
  for (int i = 0; i < kDof; ++i) {
    const double* c = x + kPerDof * i;
    g.p(i) = c[0];
    g.v(i) = c[1];
    g.x11(i) = c[2] * c[2];
    g.x12(i) = c[2] * c[3];
    g.x22(i) = c[3] * c[3] + c[4] * c[4];
    g.w1(i) = c[5];
    g.w2(i) = c[6];
  }
  g.lambda = bandwidth_.lambda;
  const Evaluation ev = evaluate(x);
  g.gamma = std::sqrt(ev.gamma2);
  control::derive_feedback(g);
  return g;
}

std::vector<double> Evaluator::encode(const control::GainSet& g) const {
  std::vector<double> x(kDim);
  for (int i = 0; i < kDof; ++i) {
    double* c = x.data() + kPerDof * i;
    const double l11 = std::sqrt(std::max(g.x11(i), 0.0));
    const double l21 = l11 > 0 ? g.x12(i) / l11 : 0.0;
    const double l22 = std::sqrt(std::max(g.x22(i) - l21 * l21, 0.0));
    const double v[kPerDof] = {g.p(i), g.v(i), l11, l21, l22, g.w1(i), g.w2(i)};
    for (int j = 0; j < kPerDof; ++j) {
      const auto d = static_cast<std::size_t>(kPerDof * i + j);
      c[j] = std::clamp(v[j], bounds_.lo[d], bounds_.hi[d]);
    }
  }
  return x;
}

Report20 Evaluator::report20(const double* x) {
  Report20 r;
  const Evaluation ev = evaluate(x);
  const Vec12 x_o = observer::observer_gain(bandwidth_.lambda, mbar_diag_);
  const Eigen::SelfAdjointEigenSolver<Mat12> es(rate_.M, Eigen::EigenvaluesOnly);
  const double lmin = es.eigenvalues()(0), lmax = es.eigenvalues()(11);
  const double xmax = x_o.maxCoeff(), xmin = x_o.minCoeff();
  const double w2 = (1.0 / lmin) * 2.0 * scenario_.optimizer.kappa * lmax * xmax * xmax /
                    (scenario_.observer.pi0 * xmin);
  r.lhs = ev.gamma2 * w2;
  double s2 = 0;
  for (int i = 0; i < kDof; ++i) {
    const double* c = x + kPerDof * i;
    double excess = 0, k1 = 0, k2 = 0;
    if (traits_.uses_hinf) dof_gamma2(c[0], c[1], c[2], c[3], c[4], c[5], c[6], &excess, &k1, &k2);
    const double u = k1 * e_(i) + k2 * de_(i);
    s2 += e_(i) * e_(i) + de_(i) * de_(i) + u * u;
  }
  r.rhs = std::sqrt(s2);
  return r;
}

}  // namespace uvms::opt

#include "optimizer/evaluation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "plant/plant.hpp"

namespace uvms::opt {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A non-finite term (an exploding candidate) counts as this much violation.
constexpr double kHugeExcess = 1e6;

double finite_or_huge(double v) { return std::isfinite(v) ? v : kHugeExcess; }

}  // namespace

double dof_gamma2_x(double p, double v, double x11, double x12, double x22, double w1, double w2,
                    const control::HinfWeights& w, double* excess, double* k1, double* k2) {
  // A X = [x12, x22; -p x11 - v x12, -p x12 - v x22]; Q = A X + X A' + b W + W' b'.
  const double ax21 = -p * x11 - v * x12, ax22 = -p * x12 - v * x22;
  const double q11 = 2.0 * x12;
  const double q12 = x22 + ax21 + w1;
  const double q22 = 2.0 * ax22 + 2.0 * w2;
  // S' S = X C1'C1 X + rho^2 W' W, C1'C1 = diag(c_e^2, c_de^2).
  const double ce2 = w.c_e * w.c_e, cde2 = w.c_de * w.c_de, r2 = w.rho * w.rho;
  const double s11 = ce2 * x11 * x11 + cde2 * x12 * x12 + r2 * w1 * w1;
  const double s12 = ce2 * x11 * x12 + cde2 * x12 * x22 + r2 * w1 * w2;
  const double s22 = ce2 * x12 * x12 + cde2 * x22 * x22 + r2 * w2 * w2;
  const double r11 = -(q11 + s11), r12 = -(q12 + s12), r22 = -(q22 + s22);
  const double det_x = x11 * x22 - x12 * x12;
  *k1 = (w1 * x22 - w2 * x12) / det_x;
  *k2 = (w2 * x11 - w1 * x12) / det_x;
  const double det_r = r11 * r22 - r12 * r12;
  if (r11 > 0 && det_r > 0 && x11 > 0 && det_x > 0) {
    *excess = 0;
    return r11 / det_r;
  }
  const double half_tr = 0.5 * (r11 + r22);
  const double rad = std::sqrt(0.25 * (r11 - r22) * (r11 - r22) + r12 * r12);
  // lambda_min(R) <= 0 here; at exactly 0 count a tiny excess so that the point stays infeasible.
  *excess = std::max(rad - half_tr, std::numeric_limits<double>::min());
  return kInf;
}

double dof_gamma2(double p, double v, double l11, double l21, double l22, double w1, double w2,
                  const control::HinfWeights& w, double* excess, double* k1, double* k2) {
  return dof_gamma2_x(p, v, l11 * l11, l11 * l21, l21 * l21 + l22 * l22, w1, w2, w, excess, k1,
                      k2);
}

double dof_gamma2(double p, double v, double l11, double l21, double l22, double w1, double w2,
                  double* excess, double* k1, double* k2) {
  return dof_gamma2(p, v, l11, l21, l22, w1, w2, control::HinfWeights{}, excess, k1, k2);
}

DofDesignVars structured_design(double p, double v, double s, const control::HinfWeights& w,
                                double shrink, bool lmi_vars) {
  DofDesignVars out;
  if (!(p > 0.0) || !(v > 0.0) || !(s > 0.0) || !std::isfinite(p) || !std::isfinite(v) ||
      !std::isfinite(s) || !(w.rho > 0.0)) {
    return out;
  }
  // gamma_star and riccati_closed_form without their checks and diagnostics (the evaluation's
  // inner loop; the shared arithmetic is control::detail's): F_w at its peak s*,
  // 1/gamma*^2 = 1/F + 1/rho^2, level^2 = s^2 gamma*^2, kappa = 1/level^2 - 1/rho^2; no square
  // root for the level itself.
  const double ce2 = w.c_e * w.c_e, cde2 = w.c_de * w.c_de;
  double peak = 0;
  const double F = control::detail::weighted_peak_norm_sq(p, v, ce2, cde2, &peak);
  const double inv_r2 = 1.0 / (w.rho * w.rho);
  const double level2 = s * s / (1.0 / F + inv_r2);
  out.level2 = level2;
  if (!(level2 > 0.0) || !std::isfinite(level2)) return out;
  const double kappa = 1.0 / level2 - inv_r2;
  double a = 0, c = 0, d = 0, root1 = 0, root2 = 0;
  if (!control::detail::closed_form_p(p, v, kappa, ce2, cde2, &a, &c, &d, &root1, &root2)) {
    return out;
  }
  const double det = a * d - c * c;
  if (!(a > 0.0) || !(det > 0.0) || !std::isfinite(det)) return out;
  out.k1 = -c * inv_r2;
  out.k2 = -d * inv_r2;
  if (!lmi_vars) {
    out.valid = std::isfinite(out.k1) && std::isfinite(out.k2);
    return out;
  }
  const double f = (1.0 - shrink) / det;
  out.x11 = f * d;
  out.x12 = -f * c;
  out.x22 = f * a;
  out.w1 = out.k1 * out.x11 + out.k2 * out.x12;
  out.w2 = out.k1 * out.x12 + out.k2 * out.x22;
  out.valid = std::isfinite(out.w1) && std::isfinite(out.w2);
  return out;
}

double level_factor_of(double p, double v, double k1, double k2, const control::HinfWeights& w) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double r2 = w.rho * w.rho;
  const double c = -k1 * r2, d = -k2 * r2;
  const double ce2 = w.c_e * w.c_e, cde2 = w.c_de * w.c_de;
  // From c = c_e^2 / (p + sqrt(p^2 - kappa c_e^2)) (or d's formula when c_e = 0), kappa.
  double kappa = nan;
  if (ce2 > 0.0 && c > 0.0) {
    const double root = ce2 / c - p;
    if (root >= 0.0) kappa = (p * p - root * root) / ce2;
  } else if (d > 0.0) {
    const double m = 2.0 * c + cde2;
    const double root = m / d - v;
    if (m > 0.0 && root >= 0.0) kappa = (v * v - root * root) / m;
  }
  const double inv_g2 = kappa + 1.0 / r2;
  if (!(inv_g2 > 0.0)) return nan;
  return std::sqrt(1.0 / inv_g2) / control::gamma_star(p, v, w);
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

namespace {

// The characteristic cubic z^3 + c[2] z^2 + c[1] z + c[0] of the loop behind the actuator.
std::array<double, 3> lagged_loop_cubic(double ke, double kde, double dt, double alpha) {
  const double h = 0.5 * dt * dt, b = 1.0 - alpha;
  const double m00 = 1.0 + h * alpha * ke, m01 = dt + h * alpha * kde, m02 = h * b;
  const double m10 = dt * alpha * ke, m11 = 1.0 + dt * alpha * kde, m12 = dt * b;
  const double m20 = alpha * ke, m21 = alpha * kde, m22 = b;
  // -trace, the principal 2x2 minors, -det.
  return {-(m00 * (m11 * m22 - m12 * m21) - m01 * (m10 * m22 - m12 * m20) +
            m02 * (m10 * m21 - m11 * m20)),
          (m00 * m11 - m01 * m10) + (m00 * m22 - m02 * m20) + (m11 * m22 - m12 * m21),
          -(m00 + m11 + m22)};
}

}  // namespace

bool lagged_loop_within(double ke, double kde, double dt, double alpha, double radius) {
  if (!(alpha < 1.0)) return sampled_spectral_radius(ke, kde, dt) <= radius;
  const std::array<double, 3> c = lagged_loop_cubic(ke, kde, dt, alpha);
  // Jury's conditions for w^3 + a2 w^2 + a1 w + a0, z = radius w: every root inside |z| < radius.
  const double a2 = c[2] / radius, a1 = c[1] / (radius * radius),
               a0 = c[0] / (radius * radius * radius);
  return 1.0 + a2 + a1 + a0 > 0.0 && 1.0 - a2 + a1 - a0 > 0.0 && std::abs(a0) < 1.0 &&
         std::abs(1.0 - a0 * a0) > std::abs(a1 - a0 * a2);
}

double sampled_spectral_radius(double ke, double kde, double dt, double alpha) {
  if (!(alpha < 1.0)) return sampled_spectral_radius(ke, kde, dt);
  const std::array<double, 3> cc = lagged_loop_cubic(ke, kde, dt, alpha);
  const double c0 = cc[0], c1 = cc[1], c2 = cc[2];
  // The closed form of the depressed cubic z = t - c2 / 3, t^3 + pp t + qq = 0.
  const double s = c2 / 3.0;
  const double pp = c1 - c2 * c2 / 3.0;
  const double qq = 2.0 * s * s * s - s * c1 + c0;
  const double disc = 0.25 * qq * qq + pp * pp * pp / 27.0;
  if (disc > 0) {
    // One real root, a complex pair: the real root r, the pair's modulus sqrt(-c0 / r).
    const double sq = std::sqrt(disc);
    const double t = std::cbrt(-0.5 * qq + sq) + std::cbrt(-0.5 * qq - sq);
    const double r = t - s;
    const double pair2 = r != 0.0 ? -c0 / r : 0.0;
    return std::max(std::abs(r), std::sqrt(std::abs(pair2)));
  }
  const double m = 2.0 * std::sqrt(std::max(-pp / 3.0, 0.0));
  const double arg = m > 0 ? std::clamp(3.0 * qq / (pp * m), -1.0, 1.0) : 0.0;
  const double theta = std::acos(arg) / 3.0;
  double rad = 0;
  for (int j = 0; j < 3; ++j) {
    const double t = m * std::cos(theta - 2.0 * std::numbers::pi * j / 3.0);
    rad = std::max(rad, std::abs(t - s));
  }
  return rad;
}

Eigen::Matrix2d expm_companion(double a21, double a22, double t) {
  // Eigenvalues mu +- delta, mu = a22 / 2, delta^2 = mu^2 + a21:
  // exp(A t) = e^(mu t) [c I + s (A - mu I)], c = cosh(delta t), s = sinh(delta t) / delta.
  const double mu = 0.5 * a22;
  const double d2 = mu * mu + a21;
  const double x = d2 * t * t;
  // gc = e^(mu t) c, gs = e^(mu t) s. The real case takes two exponentials, e^((mu +- delta) t),
  // instead of exp, cosh and sinh (the evaluation's inner loop; the relative cancellation
  // error of (e+ - e-) / 2 delta is eps / (delta t) < 1e-11 above the series' range).
  double gc, gs;
  if (std::abs(x) < 1e-8) {
    const double g = std::exp(mu * t);
    gc = g * (1.0 + 0.5 * x);
    gs = g * t * (1.0 + x / 6.0);
  } else if (d2 > 0) {
    const double d = std::sqrt(d2);
    const double ep = std::exp((mu + d) * t), em = std::exp((mu - d) * t);
    gc = 0.5 * (ep + em);
    gs = 0.5 * (ep - em) / d;
  } else {
    const double w = std::sqrt(-d2);
    const double g = std::exp(mu * t);
    gc = g * std::cos(w * t);
    gs = g * std::sin(w * t) / w;
  }
  Eigen::Matrix2d E;
  E << gc - gs * mu, gs, gs * a21, gc + gs * (a22 - mu);
  return E;
}

SnapshotNoise snapshot_noise(const config::Scenario& s) {
  const plant::NoiseLevels n = plant::noise_levels(s);
  return SnapshotNoise{n.sigma_q, n.sigma_dq};
}

DesignSpace::DesignSpace(const config::Scenario& s)
    : param_(s.optimizer.parametrization),
      per_dof_(param_ == config::Parametrization::kStructured ? kStructuredPerDof : kPerDof),
      s_max_(s.optimizer.s_max),
      weights_(control::dof_weights(s.hinf)) {
  const auto& g = s.gains;
  const auto n = static_cast<std::size_t>(dim());
  bounds_.lo.resize(n);
  bounds_.hi.resize(n);
  for (int i = 0; i < kDof; ++i) {
    const auto base = static_cast<std::size_t>(per_dof_ * i);
    if (param_ == config::Parametrization::kStructured) {
      const double lo[kStructuredPerDof] = {g.p_min, g.v_min, kMinLevelFactor};
      const double hi[kStructuredPerDof] = {g.p_max, g.v_max, s_max_};
      for (int j = 0; j < kStructuredPerDof; ++j) {
        bounds_.lo[base + static_cast<std::size_t>(j)] = lo[j];
        bounds_.hi[base + static_cast<std::size_t>(j)] = hi[j];
      }
    } else {
      const double lo[kPerDof] = {g.p_min, g.v_min, g.chol_diag_min, -g.chol_off_max,
                                  g.chol_diag_min, -g.w_max, -g.w_max};
      const double hi[kPerDof] = {g.p_max, g.v_max, g.chol_diag_max, g.chol_off_max,
                                  g.chol_diag_max, g.w_max, g.w_max};
      for (int j = 0; j < kPerDof; ++j) {
        bounds_.lo[base + static_cast<std::size_t>(j)] = lo[j];
        bounds_.hi[base + static_cast<std::size_t>(j)] = hi[j];
      }
    }
  }
  for (std::size_t d = 0; d < bounds_.dim(); ++d) {
    if (!(bounds_.lo[d] < bounds_.hi[d])) {
      throw std::invalid_argument(
          "gains: every search bound needs min < max (check p_, v_, chol_, w_max, lambda_)");
    }
  }
}

bool DesignSpace::put_design(int dof, double p, double v, double s, double* x) const {
  const auto base = static_cast<std::size_t>(per_dof_ * dof);
  if (param_ == config::Parametrization::kStructured) {
    const double vals[kStructuredPerDof] = {p, v, s};
    for (std::size_t j = 0; j < kStructuredPerDof; ++j) {
      x[base + j] = std::clamp(vals[j], bounds_.lo[base + j], bounds_.hi[base + j]);
    }
    return structured_design(x[base], x[base + 1], x[base + 2],
                             weights_[static_cast<std::size_t>(dof)])
        .valid;
  }
  const DofDesignVars d = structured_design(p, v, s, weights_[static_cast<std::size_t>(dof)]);
  if (!d.valid) return false;
  const double l11 = std::sqrt(d.x11);
  const double l21 = d.x12 / l11;
  const double l22 = std::sqrt(std::max(d.x22 - l21 * l21, 0.0));
  const double vals[kPerDof] = {p, v, l11, l21, l22, d.w1, d.w2};
  for (std::size_t j = 0; j < kPerDof; ++j) {
    x[base + j] = std::clamp(vals[j], bounds_.lo[base + j], bounds_.hi[base + j]);
  }
  return true;
}

Evaluator::Evaluator(const model::Model& nominal, const config::Scenario& s)
    : model_(nominal), data_(nominal), scenario_(s), space_(s) {
  const auto& o = s.optimizer;
  dt_ = 1.0 / s.controller.rate_hz;
  rho_max_ = o.max_spectral_radius;
  points_ = o.horizon_points;
  h_ = points_ > 1 ? o.horizon_s / (points_ - 1) : 0.0;
  for (int i = 0; i < 12; ++i) tau_max_(i) = s.plant.tau_max[static_cast<std::size_t>(i)];
  epsilon_ = o.cost_epsilon;
  noise_k_ = o.noise_band_sigmas;
  const Vec12 lag = observer::actuator_time_constants(s.actuators);
  for (int i = 0; i < kDof; ++i) lag_alpha_(i) = lag(i) > 0 ? 1.0 - std::exp(-dt_ / lag(i)) : 1.0;
  double rho2_max = 0, f_max = 0;
  for (const auto& w : space_.weights()) {
    rho2_max = std::max(rho2_max, w.rho * w.rho);
    f_max = std::max(f_max, control::weighted_open_loop_norm_sq(s.gains.p_min, s.gains.v_min, w));
  }
  hinf_cap_ = space_.s_max() * space_.s_max() * rho2_max;
  u0_cap_ = std::isfinite(f_max) && f_max > 0 ? f_max : 1.0;

  // The observer's Mbar: M_q at its state 0, the scenario's initial state.
  const plant::InitialState init = plant::initial_state(config::initial_of(s));
  Vec12 q0;
  q0.head<3>() = init.p;
  q0.segment<3>(3) = model::euler_from_quaternion(init.quat);
  q0.tail<6>() = init.q_m;
  model::dynamics_q(model_, data_, q0, Vec12::Zero());
  mbar_diag_ = data_.M_q.diagonal();

  const auto& g = s.gains;
  seed_ = encode(control::default_gains(g, s.hinf));
  if (structured()) {
    // The seed's level factor exactly (encode recovers it from K only up to round-off).
    for (int i = 0; i < kDof; ++i) {
      seed_[static_cast<std::size_t>(per_dof() * i + 2)] =
          std::clamp(g.gamma_factor, kMinLevelFactor, space_.s_max());
    }
  }
  prepare(Snapshot{.q = q0});
}

void Evaluator::prepare(const Snapshot& snap) {
  snap_ = snap;
  traits_ = control::law_traits(snap.law);
  level_cap_ = traits_.uses_hinf ? hinf_cap_ : u0_cap_;
  const double mean_tie = structured() ? kVelocityTieBreak : 0.0;
  const double eps = structured() ? epsilon_ : 0.0;
  infeasible_offset_ = (1.0 + mean_tie) * (1.0 + kDof * eps) * (1.0 + 1e-3) * level_cap_;

  noise_on_ = noise_k_ > 0 && ((snap.noise.sigma_q.array() != 0.0).any() ||
                               (snap.noise.sigma_dq.array() != 0.0).any());
  observer::inertia_rate(model_, data_, snap.q, snap.dq, rate_);
  const observer::BandwidthBounds bb = observer::bandwidth_bounds(scenario_.gains);
  const Vec12 requested = observer::capped_bandwidth(Vec12::Constant(bb.max), scenario_, mbar_diag_,
                                                     snap.noise.sigma_dq);
  bandwidth_ = observer::limit_bandwidth(requested, bb, rate_, mbar_diag_, dt_, scenario_.observer);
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
  bm_sq_ = bm_.cwiseAbs2();
  // The estimate's own noise at the rule's bandwidth, lambda_i Mbar_ii sigma_dq,i (the observer's
  // direct path from dq; candidate-independent), added in quadrature.
  observer_var_ = Vec12::Zero();
  if (noise_on_ && traits_.uses_estimate) {
    observer_var_ = (bandwidth_.lambda.cwiseProduct(mbar_diag_).cwiseProduct(snap.noise.sigma_dq))
                        .cwiseAbs2();
  }
  e_ = control::tracking_error(snap.q, snap.q_d);
  de_ = snap.dq - snap.dq_d;
}

bool Evaluator::dof_vars(int i, const double* x, bool lmi_vars, double* p, double* v,
                         DofDesignVars* d) const {
  const double* c = x + per_dof() * i;
  *p = c[0];
  *v = c[1];
  if (structured()) {
    *d = structured_design(c[0], c[1], c[2], space_.weights()[static_cast<std::size_t>(i)],
                           control::kSeedShrink, lmi_vars);
    return d->valid;
  }
  d->x11 = c[2] * c[2];
  d->x12 = c[2] * c[3];
  d->x22 = c[3] * c[3] + c[4] * c[4];
  d->w1 = c[5];
  d->w2 = c[6];
  d->valid = true;
  return true;
}

Evaluation Evaluator::evaluate(const double* x) {
  Evaluation ev;
  double gamma2 = 0, gamma2_sum = 0, v_sum = 0;
  std::array<double, kDof> ke, kde, xe, xd;  // every entry set in the DOF loop below
  std::array<Eigen::Matrix2d, kDof> phi;
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    double p = 0, v = 0, k1 = 0, k2 = 0, g2 = 0;
    DofDesignVars d;
    // Structured: K and the level only; X and W (for the wire) are derived in gains().
    const bool have = dof_vars(i, x, false, &p, &v, &d);
    if (traits_.uses_hinf) {
      double excess = 0;
      if (have && structured()) {
        // The design's level (s gamma*)^2: what the Riccati solution guarantees, exact in
        // (p, v, s); K is the design's. A valid design is LMI-feasible by construction (the
        // stabilising Riccati solution exists; tests/optimizer/evaluation_test.cpp checks the
        // LMI and a frequency sweep on random candidates), so (19) costs nothing here. The
        // LMI's own gamma at the shrunk X can sit a little below the level and would make the
        // cost depend on v through the shrink where the level does not.
        excess = 0;
        k1 = d.k1;
        k2 = d.k2;
        g2 = d.level2;
      } else if (have) {
        g2 = dof_gamma2_x(p, v, d.x11, d.x12, d.x22, d.w1, d.w2, space_.weights()[k], &excess, &k1, &k2);
      } else {
        excess = kHugeExcess;  // structured: a design that cannot exist (bad input)
        g2 = kInf;
      }
      ev.lmi_excess += finite_or_huge(excess);
      if (excess != 0) g2 = kInf;
    } else {
      g2 = control::weighted_open_loop_norm_sq(p, v, space_.weights()[k]);
    }
    ev.gamma2_dof(i) = g2;
    if (std::isfinite(g2)) {
      gamma2 = std::max(gamma2, g2);
      gamma2_sum += g2;
      ev.level_excess += std::max(0.0, g2 / level_cap_ - 1.0);
    } else if (!traits_.uses_hinf) {
      ev.level_excess += kHugeExcess;
    }
    v_sum += v / scenario_.gains.v_max;
    ke[k] = -p + k1;
    kde[k] = -v + k2;
    // Behind an actuator, Jury's test decides; the cubic's roots (which cost more than the
    // rest of the evaluation) only where the bound fails, for the graded excess.
    double rho = sampled_spectral_radius(ke[k], kde[k], dt_);
    if (lag_alpha_(i) < 1.0) {
      rho = lagged_loop_within(ke[k], kde[k], dt_, lag_alpha_(i), rho_max_)
                ? std::min(rho, rho_max_)
                : std::max(sampled_spectral_radius(ke[k], kde[k], dt_, lag_alpha_(i)),
                           std::nextafter(rho_max_, 2.0));
    }
    ev.spectral_radius_max = std::max(ev.spectral_radius_max, rho);
    ev.stability_excess += finite_or_huge(std::max(0.0, rho - rho_max_));
    phi[k] = expm_companion(ke[k], kde[k], h_);
    xe[k] = e_(i);
    xd[k] = de_(i);
  }
  // (21) on the frozen horizon, with the noise band of the gains.
  if (noise_on_) {
    Vec12 sa;
    for (int i = 0; i < kDof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double a = ke[k] * snap_.noise.sigma_q(i), b = kde[k] * snap_.noise.sigma_dq(i);
      // the variance of DOF i's feedback acceleration
      sa(i) = a * a + b * b;
    }
    // Independent noise per DOF: the variance of row i of T^-T M sigma is sum_j bm_ij^2 sa_j.
    ev.noise_band.noalias() = bm_sq_.lazyProduct(sa);
    ev.noise_band = noise_k_ * (ev.noise_band + observer_var_).cwiseSqrt();
  }
  Vec12 acc, tau;
  for (int n = 0; n < points_; ++n) {
    for (int i = 0; i < kDof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      acc(i) = ke[k] * xe[k] + kde[k] * xd[k];
    }
    tau.noalias() = bm_.lazyProduct(acc);  // inlined fixed-size product (no GEMV call)
    tau += b0_;
    if (n == 0) ev.tau_now = tau;
    for (int i = 0; i < kDof; ++i) {
      const double r = (std::abs(tau(i)) + ev.noise_band(i)) / tau_max_(i);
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
  const double violation = ev.lmi_excess + ev.level_excess + ev.torque_excess +
                           ev.stability_excess + ev.observer_excess;
  ev.feasible = violation == 0 && std::isfinite(gamma2);
  double feasible_cost = gamma2;
  if (structured()) {
    feasible_cost = gamma2 * (1.0 + kVelocityTieBreak * v_sum / kDof) + epsilon_ * gamma2_sum;
  }
  ev.cost = ev.feasible ? feasible_cost : infeasible_offset_ + std::min(violation, 1e12);
  return ev;
}

control::GainSet Evaluator::gains(const double* x) {
  control::GainSet g;
  for (int i = 0; i < kDof; ++i) {
    double p = 0, v = 0;
    DofDesignVars d;
    dof_vars(i, x, true, &p, &v, &d);
    g.p(i) = p;
    g.v(i) = v;
    g.x11(i) = d.x11;
    g.x12(i) = d.x12;
    g.x22(i) = d.x22;
    g.w1(i) = d.w1;
    g.w2(i) = d.w2;
  }
  g.lambda = bandwidth_.lambda;
  const Evaluation ev = evaluate(x);
  g.gamma = std::sqrt(ev.gamma2);
  control::derive_feedback(g);
  return g;
}

std::vector<double> Evaluator::encode(const control::GainSet& g) const {
  std::vector<double> x(static_cast<std::size_t>(dim()));
  for (int i = 0; i < kDof; ++i) {
    double* c = x.data() + per_dof() * i;
    if (structured()) {
      // s from K (the Riccati gain of a structured design); anything else: the default factor.
      const double det = g.x11(i) * g.x22(i) - g.x12(i) * g.x12(i);
      double s = std::numeric_limits<double>::quiet_NaN();
      if (g.x11(i) > 0 && det > 0) {
        const double k1 = (g.w1(i) * g.x22(i) - g.w2(i) * g.x12(i)) / det;
        const double k2 = (g.w2(i) * g.x11(i) - g.w1(i) * g.x12(i)) / det;
        s = level_factor_of(g.p(i), g.v(i), k1, k2, space_.weights()[static_cast<std::size_t>(i)]);
      }
      if (!std::isfinite(s)) s = scenario_.gains.gamma_factor;
      const double v[kStructuredPerDof] = {g.p(i), g.v(i), s};
      for (int j = 0; j < kStructuredPerDof; ++j) {
        const auto d = static_cast<std::size_t>(per_dof() * i + j);
        c[j] = std::clamp(v[j], bounds().lo[d], bounds().hi[d]);
      }
      continue;
    }
    const double l11 = std::sqrt(std::max(g.x11(i), 0.0));
    const double l21 = l11 > 0 ? g.x12(i) / l11 : 0.0;
    const double l22 = std::sqrt(std::max(g.x22(i) - l21 * l21, 0.0));
    const double v[kPerDof] = {g.p(i), g.v(i), l11, l21, l22, g.w1(i), g.w2(i)};
    for (int j = 0; j < kPerDof; ++j) {
      const auto d = static_cast<std::size_t>(per_dof() * i + j);
      c[j] = std::clamp(v[j], bounds().lo[d], bounds().hi[d]);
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
    const auto k = static_cast<std::size_t>(i);
    double p = 0, v = 0, k1 = 0, k2 = 0, excess = 0;
    DofDesignVars d;
    dof_vars(i, x, true, &p, &v, &d);
    if (traits_.uses_hinf && d.valid) {
      dof_gamma2_x(p, v, d.x11, d.x12, d.x22, d.w1, d.w2, space_.weights()[k], &excess, &k1, &k2);
    }
    // sigma = z of the weighted output.
    const double u = k1 * e_(i) + k2 * de_(i);
    const auto& w = space_.weights()[k];
    s2 += w.c_e * w.c_e * e_(i) * e_(i) + w.c_de * w.c_de * de_(i) * de_(i) +
          w.rho * w.rho * u * u;
  }
  r.rhs = std::sqrt(s2);
  return r;
}

}  // namespace uvms::opt

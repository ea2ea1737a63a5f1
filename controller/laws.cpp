#include "controller/laws.hpp"

#include <cmath>

namespace uvms::control {

namespace {
constexpr double kPi = 3.14159265358979323846;

bool finite(const Vec12& v) { return v.allFinite(); }
}  // namespace

bool derive_feedback(GainSet& g) {
  Mat12x2 K;
  for (int i = 0; i < 12; ++i) {
    const double a = g.x11(i), b = g.x12(i), c = g.x22(i);
    const double det = a * c - b * b;
    if (!(a > 0 && det > 0)) return false;
    // [w1 w2] [c -b; -b a] / det
    K(i, 0) = (g.w1(i) * c - g.w2(i) * b) / det;
    K(i, 1) = (-g.w1(i) * b + g.w2(i) * a) / det;
  }
  g.K = K;
  return true;
}

std::optional<std::string> check_gains(const GainSet& g, const config::GainsSection& b) {
  const Vec12* all[] = {&g.p, &g.v, &g.x11, &g.x12, &g.x22, &g.w1, &g.w2, &g.lambda};
  for (const Vec12* v : all) {
    if (!finite(*v)) return std::string("a value is not finite");
  }
  for (int i = 0; i < 12; ++i) {
    const std::string dof = " of DOF " + std::to_string(i);
    if (g.p(i) < b.p_min || g.p(i) > b.p_max) return "p" + dof + " is outside its bounds";
    if (g.v(i) < b.v_min || g.v(i) > b.v_max) return "v" + dof + " is outside its bounds";
    if (std::abs(g.w1(i)) > b.w_max || std::abs(g.w2(i)) > b.w_max) {
      return "W" + dof + " is outside its bounds";
    }
    if (g.lambda(i) < b.lambda_min || g.lambda(i) > b.lambda_max) {
      return "lambda" + dof + " is outside its bounds";
    }
    const double det = g.x11(i) * g.x22(i) - g.x12(i) * g.x12(i);
    if (!(g.x11(i) > 0 && det > 0)) return "X" + dof + " is not positive definite";
  }
  return std::nullopt;
}

LawTraits law_traits(config::ControlLaw law) {
  using L = config::ControlLaw;
  switch (law) {
    case L::kProposed: return {true, true, true, true};
    case L::kCtcNdo: return {true, true, false, true};
    case L::kCtcHinf: return {true, false, true, true};
    case L::kCtc: return {true, false, false, true};
    case L::kSmc: return {true, false, false, false};
    case L::kPid: return {false, false, false, false};
    case L::kHinfKleinman: return {true, false, true, false};
  }
  return {true, false, false, false};
}

Vec12 tracking_error(const Vec12& q, const Vec12& q_d) {
  Vec12 e = q - q_d;
  e(5) = std::remainder(e(5), 2.0 * kPi);  // yaw to [-pi, pi]
  if (e(5) == -kPi) e(5) = kPi;
  return e;
}

ControlLaw::ControlLaw(const model::Model& nominal, config::ControlLaw law,
                       const config::ControllerSection& controller,
                       const config::PlantSection& plant, const model::Terms& terms)
    : model_(nominal),
      data_(nominal),
      law_(law),
      traits_(law_traits(law)),
      terms_(terms),
      cfg_(controller) {
  for (int i = 0; i < 12; ++i) tau_max_(i) = plant.tau_max[static_cast<std::size_t>(i)];
}

const LawOutput& ControlLaw::compute(const LawInput& in, double dt) {
  out_.valid = finite(in.q) && finite(in.dq) && finite(in.q_d) && finite(in.dq_d) &&
               finite(in.ddq_d) && (!in.have_estimate || finite(in.tau_c));
  if (!out_.valid) {
    out_.tau_body.setZero();
    out_.tau_body_unsat.setZero();
    out_.saturated = false;
    return out_;
  }
  out_.e = tracking_error(in.q, in.q_d);
  out_.de = in.dq - in.dq_d;
  const Vec12& e = out_.e;
  const Vec12& de = out_.de;

  if (traits_.model_based) {
    model::dynamics_q(model_, data_, in.q, in.dq, model::Vec3::Zero(), terms_);  // nominal, no current
  } else {
    model::velocity_transform(in.q, data_.T);
  }

  using L = config::ControlLaw;
  Vec12 acc;
  switch (law_) {
    case L::kSmc: {
      // Standard sliding mode (the printed eq. 40 drops ddq_d and C; DESIGN.md section 6):
      // s = de + lambda e; tau = M (ddq_d - lambda de - k1 s - k2 sat(s / phi)) + H.
      for (int i = 0; i < 12; ++i) {
        const auto k = static_cast<std::size_t>(i);
        const double s = de(i) + cfg_.smc_lambda[k] * e(i);
        const double sat = std::clamp(s / cfg_.smc_phi[k], -1.0, 1.0);
        acc(i) = in.ddq_d(i) - cfg_.smc_lambda[k] * de(i) - cfg_.smc_k1[k] * s - cfg_.smc_k2[k] * sat;
      }
      out_.tau_q.noalias() = data_.M_q * acc;
      out_.tau_q += data_.H_q;
      break;
    }
    case L::kPid: {
      // Incremental (velocity-form) PID on e' = q_d - q; the output is clamped at the
      // eq. 39 limits below and the clamped value carried forward (anti-windup).
      const Vec12 ep = -e;
      if (!pid_started_) {
        pid_e1_ = ep;
        pid_e2_ = ep;
        pid_u_.setZero();
        pid_started_ = true;
      }
      for (int i = 0; i < 12; ++i) {
        const auto k = static_cast<std::size_t>(i);
        pid_u_(i) += cfg_.pid_kp[k] * (ep(i) - pid_e1_(i)) + cfg_.pid_ki[k] * dt * ep(i) +
                     cfg_.pid_kd[k] * (ep(i) - 2.0 * pid_e1_(i) + pid_e2_(i)) / dt;
      }
      pid_e2_ = pid_e1_;
      pid_e1_ = ep;
      out_.tau_q = pid_u_;
      break;
    }
    default: {
      // Computed torque (eq. 17): tau = M (ddq_d - V de - P e + u) + H - tau_c, u = K x.
      Vec12 fb, u;
      for (int i = 0; i < 12; ++i) {
        fb(i) = -gains_.v(i) * de(i) - gains_.p(i) * e(i);
        u(i) = traits_.uses_hinf ? gains_.K(i, 0) * e(i) + gains_.K(i, 1) * de(i) : 0.0;
        acc(i) = in.ddq_d(i) + fb(i) + u(i);
      }
      out_.hinf_share = 0;
      if (traits_.uses_hinf) {
        const double mu = (data_.M_q * u).norm(), mf = (data_.M_q * fb).norm();
        if (mu + mf > 0) out_.hinf_share = mu / (mu + mf);
      }
      out_.tau_q.noalias() = data_.M_q * acc;
      out_.tau_q += data_.H_q;
      if (traits_.uses_estimate && in.have_estimate) out_.tau_q -= in.tau_c;
      break;
    }
  }

  // tau_body = T^-T tau_q: solve T^T x = tau_q (T is block diagonal and well conditioned
  // away from pitch = +-90 deg).
  out_.tau_body_unsat = data_.T.transpose().partialPivLu().solve(out_.tau_q);
  out_.saturated = false;
  for (int i = 0; i < 12; ++i) {
    const double lim = tau_max_(i);
    const double u = out_.tau_body_unsat(i);
    out_.saturated = out_.saturated || std::abs(u) > lim;
    out_.tau_body(i) = std::clamp(u, -lim, lim);
  }
  if (law_ == L::kPid && out_.saturated) {
    pid_u_.noalias() = data_.T.transpose() * out_.tau_body;  // carry the clamped output
  }
  return out_;
}

}  // namespace uvms::control

#include "controller/controller.hpp"

#include <algorithm>
#include <cmath>

#include "controller/gains.hpp"

namespace uvms::control {

double ControllerStats::ee_rms() const {
  return steps == 0 ? 0.0 : std::sqrt(ee_sq_sum / static_cast<double>(steps));
}

double ControllerStats::gamma_p50() const {
  if (gammas.empty()) return 0.0;
  std::vector<double> v = gammas;  // at the end of a run only
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

double ControllerStats::share_quantile(double q) const {
  if (share_n == 0 || share_hist.empty()) return 0.0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(share_n)));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < share_hist.size(); ++b) {
    seen += share_hist[b];
    if (seen >= std::max<std::uint64_t>(rank, 1)) {
      return std::min(share_max, static_cast<double>(b + 1) / static_cast<double>(kShareBins));
    }
  }
  return share_max;
}

void Controller::record_gamma(double gamma) {
  if (stats_.gammas.size() < ControllerStats::kMaxGammaSets) stats_.gammas.push_back(gamma);
  stats_.gamma_max = std::max(stats_.gamma_max, gamma);
}

Controller::Controller(const model::Model& nominal, const config::Scenario& s, const Vec12& q0,
                       double dt)
    : reference_(nominal, config::target_of(s), s.reference, config::initial_of(s), s.plant, q0, dt),
      law_(nominal, s.controller.law, s.controller, s.plant),
      bounds_(s.gains),
      dt_(dt) {
  law_.set_gains(default_gains(s.gains, s.hinf));
  if (s.disturbance.enabled) {
    for (const auto& st : s.disturbance.steps) {
      if (first_step_t_ < 0 || st.t_s < first_step_t_) first_step_t_ = st.t_s;
    }
  }
  stats_.gammas.reserve(ControllerStats::kMaxGammaSets);
  stats_.share_hist.assign(ControllerStats::kShareBins, 0);
  record_gamma(law_.gains().gamma);
}

void Controller::skip(std::uint64_t k) {
  reference_.step(static_cast<double>(k) * dt_);
  ++stats_.skipped_steps;
}

const LawOutput& Controller::step(std::uint64_t k, const Vec12& q, const Vec12& dq,
                                  const Vec12* estimate, const model::Vec3& ee_position) {
  if (pending_ && k >= pending_step_) {
    law_.set_gains(*pending_);
    pending_.reset();
    ++stats_.gains_updates;
    record_gamma(law_.gains().gamma);
  }
  const ReferenceSample& ref = reference_.step(static_cast<double>(k) * dt_);
  input_.q = q;
  input_.dq = dq;
  input_.q_d = ref.q_d;
  input_.dq_d = ref.dq_d;
  input_.ddq_d = ref.ddq_d;
  input_.have_estimate = estimate != nullptr;
  if (estimate != nullptr) input_.tau_c = *estimate;
  const LawOutput& out = law_.compute(input_, dt_);
  ++stats_.steps;
  stats_.saturated_steps += out.saturated ? 1 : 0;
  stats_.invalid_steps += out.valid ? 0 : 1;
  if (out.valid) {
    const double share = std::clamp(out.hinf_share, 0.0, 1.0);
    const auto bin = std::min(ControllerStats::kShareBins - 1,
                              static_cast<std::size_t>(share * ControllerStats::kShareBins));
    ++stats_.share_hist[bin];
    ++stats_.share_n;
    stats_.share_max = std::max(stats_.share_max, share);
  }
  stats_.no_estimate_steps += (estimate == nullptr && k > 0) ? 1 : 0;
  const double e = (ee_position - ref.ee_d).norm();
  stats_.ee_sq_sum += e * e;
  stats_.ee_max = std::max(stats_.ee_max, e);
  stats_.ee_last = e;
  if (first_step_t_ >= 0 && static_cast<double>(k) * dt_ >= first_step_t_) {
    stats_.ee_max_after_step = std::max(stats_.ee_max_after_step, e);
  }
  return out;
}

}  // namespace uvms::control

namespace uvms::control {

std::optional<std::string> Controller::offer_gains(GainSet g, std::uint64_t switch_step) {
  std::optional<std::string> why;
  const std::uint64_t newest = pending_ ? pending_->seq : law_.gains().seq;
  if (!law_.traits().optimised) {
    why = "this law does not take optimised gains";
  } else if (auto bad = check_gains(g, bounds_)) {
    why = bad;
  } else if (g.seq <= newest) {
    why = "not newer than the gains in use";
  } else if (!derive_feedback(g)) {
    why = "X is not positive definite";
  }
  if (why) {
    ++stats_.gains_rejected;
    return why;
  }
  pending_ = g;
  pending_step_ = switch_step;
  return std::nullopt;
}

}  // namespace uvms::control

#include "lockstep/protocol.hpp"

#include <algorithm>
#include <cmath>

namespace uvms::lockstep {

std::uint64_t run_steps(const config::Scenario& s) {
  const double dt = static_cast<double>(plant::plant_options(s.plant).dt_ns) * 1e-9;
  return static_cast<std::uint64_t>(std::llround(s.duration_s / dt));
}

bool EstimateBook::put(std::uint64_t seq, const Vec12& tau_c) {
  if (!tau_c.allFinite()) {
    ++rejected_;
    return false;
  }
  Slot& e = slots_[seq % kSlots];
  e.seq = seq;
  e.tau_c = tau_c;
  e.valid = true;
  return true;
}

const Vec12* EstimateBook::find(std::uint64_t seq) const {
  const Slot& e = slots_[seq % kSlots];
  return e.valid && e.seq == seq ? &e.tau_c : nullptr;
}

EstimateBook::Pick EstimateBook::for_state_realtime(std::uint64_t k,
                                                    std::uint64_t max_age) const {
  Pick p;
  if (k == 0) return p;
  p.tau_c = find(k - 1);
  if (p.tau_c != nullptr) return p;
  p.late = true;
  const std::uint64_t oldest = std::min<std::uint64_t>({k, kSlots - 1, max_age});
  for (std::uint64_t back = 2; back <= oldest && p.tau_c == nullptr; ++back) {
    p.tau_c = find(k - back);
  }
  return p;
}

CommandStatus command_status(const control::LawOutput& out, bool uses_estimate,
                             bool estimate_missing, std::uint64_t k) {
  CommandStatus c;
  c.saturated = out.saturated;
  c.no_estimate = uses_estimate && estimate_missing && k > 0;
  c.degraded = c.no_estimate;
  c.invalid = !out.valid;
  return c;
}

Applied apply_command(plant::Plant& plant, const Vec12& tau_body, bool valid) {
  if (!valid) {
    plant.apply_safe();
    return Applied::kSafe;
  }
  return plant.apply(tau_body) == plant::CommandStatus::kRejected ? Applied::kRejected
                                                                  : Applied::kCommand;
}

bool RealtimeCommands::offer(std::uint64_t state_seq) {
  if (any_ && state_seq < newest_) return false;
  newest_ = state_seq;
  any_ = true;
  return true;
}

ObserverStep::ObserverStep(const model::Model& nominal, const config::Scenario& s, double dt)
    : nominal_(nominal), s_(s), dt_(dt), sigma_dq_(plant::noise_levels(s).sigma_dq) {}

ObserverStep::Result ObserverStep::on_state(const Vec12& q, const Vec12& dq,
                                            const Vec12& tau_commanded,
                                            const GainSet* switching) {
  Result r;
  if (!est_) {
    est_.emplace(nominal_, s_, q, dq, dt_, sigma_dq_);
    r.started = true;
    return r;
  }
  if (switching != nullptr) {
    r.switched = switch_bandwidth(*est_, *switching, s_.gains);
    r.switch_refused = !r.switched;
  }
  r.status = est_->step(q, dq, tau_commanded);
  return r;
}

}  // namespace uvms::lockstep

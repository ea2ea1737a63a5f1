#include "node/gains_follower.hpp"

#include "dds/convert.hpp"
#include "node/gains_message.hpp"

namespace uvms::node {

GainsFollower::GainsFollower(const config::Scenario& s, dds::Participant& p,
                             dds::Gate<uvms::Gains> gate, dds::Gate<uvms::Health> health_gate)
    : s_(s),
      instances_(lockstep::gains_instances(s)),
      schedule_(lockstep::gains_schedule(s)),
      timeout_(std::chrono::duration_cast<Clock::duration>(dds::seconds(s.optimizer.timeout_s))),
      book_(instances_),
      reader_(p, dds::topics::kGains, dds::topics::kGains.reader_all_profile, {}, std::move(gate)),
      optimizers_(p, s, nodes_running(s, "uvms-optimizer"), std::move(health_gate)) {}

void GainsFollower::drain() {
  // Liveness matters to the lockstep wait only; realtime takes the newest, never waits.
  if (s_.clock == config::Clock::kLockstep) optimizers_.poll(Clock::now());
  reader_.take_all([&](const uvms::Gains& m) {
    if (m.vehicle() != s_.vehicle) return;
    const control::GainSet g = from_message(m);
    if (lost_ && g.period >= lost_period_) lost_ = false;  // it is back
    book_.add(g);
  });
}

void GainsFollower::on_step(std::uint64_t k) {
  // Lockstep only: the wait for a period's gains (keep_waiting) is the only reader.
  if (instances_ == 0 || s_.clock != config::Clock::kLockstep || !schedule_.is_solve_step(k)) {
    return;
  }
  const std::uint64_t n = schedule_.period_of_solve_step(k);
  optimizers_.poll(Clock::now());
  changes_at_solve_[n] = optimizers_.changes();
  while (changes_at_solve_.size() > 64) changes_at_solve_.erase(changes_at_solve_.begin());
}

std::optional<std::uint64_t> GainsFollower::switching_at(std::uint64_t k) const {
  if (instances_ == 0) return std::nullopt;
  return schedule_.period_switching_at(k);
}

bool GainsFollower::keep_waiting(std::uint64_t n, Clock::time_point since,
                                 Clock::time_point now) const {
  if (lost_ || book_.complete(n)) return false;
  const auto it = changes_at_solve_.find(n);
  const bool same_alive = it != changes_at_solve_.end() && it->second == optimizers_.changes() &&
                          optimizers_.all_alive() &&
                          optimizers_.watched() >= static_cast<std::size_t>(instances_);
  return same_alive || now - since < timeout_;
}

std::optional<control::GainSet> GainsFollower::finish(std::uint64_t n, Clock::time_point since,
                                                      Clock::time_point now) {
  if (!book_.complete(n)) {
    ++late_periods_;
    if (!lost_) {
      lost_ = true;
      lost_period_ = n;
    }
  } else if (now - since >= timeout_) {
    ++slow_periods_;
  }
  return book_.take_period(n);
}

std::optional<control::GainSet> GainsFollower::take_newest() {
  drain();
  return book_.take_newest();
}

}  // namespace uvms::node

#include "lockstep/snapshot.hpp"

namespace uvms::lockstep {

namespace {
constexpr std::size_t kMaxPartial = 256;  // realtime keeps only the recent past
}

SnapshotAssembler::SnapshotAssembler(const config::Scenario& s, const GainsSchedule& schedule,
                                     bool lockstep)
    : law_(s.controller.law),
      noise_(opt::snapshot_noise(s)),
      schedule_(schedule),
      lockstep_(lockstep) {}

bool SnapshotAssembler::wanted(std::uint64_t seq) const {
  if (solved_any_ && seq <= last_solved_) return false;
  return lockstep_ ? schedule_.is_solve_step(seq) : true;
}

SnapshotAssembler::Partial& SnapshotAssembler::slot(std::uint64_t seq) {
  auto [it, inserted] = partial_.try_emplace(seq);
  if (inserted) {
    it->second.snap.state_seq = seq;
    it->second.snap.law = law_;
    it->second.snap.noise = noise_;
    while (partial_.size() > kMaxPartial && partial_.begin() != it) partial_.erase(partial_.begin());
  }
  return it->second;
}

void SnapshotAssembler::add_state(std::uint64_t seq, std::int64_t t_ns, const Vec12& q,
                                  const Vec12& dq) {
  if (!wanted(seq)) return;
  Partial& p = slot(seq);
  p.snap.t_ns = t_ns;
  p.snap.q = q;
  p.snap.dq = dq;
  p.state = true;
}

void SnapshotAssembler::add_reference(std::uint64_t seq, const Vec12& q_d, const Vec12& dq_d,
                                      const Vec12& ddq_d) {
  if (!wanted(seq)) return;
  Partial& p = slot(seq);
  p.snap.q_d = q_d;
  p.snap.dq_d = dq_d;
  p.snap.ddq_d = ddq_d;
  p.reference = true;
}

void SnapshotAssembler::add_estimate(std::uint64_t seq, const Vec12& tau_c) {
  if (!wanted(seq)) return;
  Partial& p = slot(seq);
  p.snap.tau_c = tau_c;
  p.estimate = true;
}

std::optional<opt::Snapshot> SnapshotAssembler::take() {
  std::optional<opt::Snapshot> out;
  for (auto it = partial_.rbegin(); it != partial_.rend(); ++it) {
    if (it->second.complete() && wanted(it->first)) {
      out = it->second.snap;
      break;
    }
  }
  if (out) partial_.erase(partial_.begin(), partial_.upper_bound(out->state_seq));
  return out;
}

void SnapshotAssembler::solved(std::uint64_t seq) {
  solved_any_ = true;
  last_solved_ = seq;
  partial_.erase(partial_.begin(), partial_.upper_bound(seq));
}

}  // namespace uvms::lockstep

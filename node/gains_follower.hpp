#pragma once
// The consumers' side of uvms/gains (the controller and the observer): one reader, the gains
// book, and the wait for a period's gains in lockstep (lockstep/gains.hpp has the
// schedule and the selection rule; this adds the DDS side and the liveness rule).
//
// Liveness comes from the optimisers' uvms/health heartbeats, not from a data timeout
// (node/peer_liveness.hpp): an optimiser that is busy solving stays alive. Lockstep step
// n P + D waits for every instance's message of period n:
//   - while every optimiser process is alive and none was lost or restarted since the
//     period's solve step n P, for as long as it takes (a solve slower than optimizer.timeout_s is
//     counted as slow, not as lost);
//   - otherwise (fewer writers alive than instances, or one of them died since n P: a
//     restarted optimiser never saw that snapshot), up to optimizer.timeout_s; then
//     the optimiser is lost: the gains in use stay (a degraded period) and later switches do
//     not wait until its messages come again.

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>

#include "config/scenario.hpp"
#include "lockstep/gains.hpp"
#include "dds/endpoint.hpp"
#include "node/peer_liveness.hpp"

namespace uvms::node {

class GainsFollower {
 public:
  using Clock = std::chrono::steady_clock;

  /// gate: the reader's (node/intake.hpp; none: every sample).
  GainsFollower(const config::Scenario& s, dds::Participant& p, dds::Gate<uvms::Gains> gate = {},
                dds::Gate<uvms::Health> health_gate = {});

  /// How many optimiser instances the consumer waits for (lockstep::gains_instances).
  int instances() const { return instances_; }
  dds::Reader<uvms::Gains>& reader() { return reader_; }

  /// Called with every state k the consumer handles, in order: notes the liveliness of the
  /// optimisers at each solve step.
  void on_step(std::uint64_t k);
  /// Takes every message of this vehicle into the book; a lost optimiser whose messages come
  /// again (for a period not yet switched) is waited for again.
  void drain();
  /// Lockstep: the period whose gains switch in at step k, if any (none without instances).
  std::optional<std::uint64_t> switching_at(std::uint64_t k) const;
  /// Lockstep: every instance's message of period n is in the book.
  bool complete(std::uint64_t n) const { return book_.complete(n); }
  /// Lockstep: true while the wait for period n, begun at `since`, goes on (see the file
  /// comment).
  bool keep_waiting(std::uint64_t n, Clock::time_point since, Clock::time_point now) const;
  /// Lockstep: ends the wait for period n begun at `since`; returns the selected gains (none if
  /// nothing feasible came) and forgets the older periods. An incomplete period marks the
  /// optimiser lost and counts a late period; a complete one after optimizer.timeout_s counts a
  /// slow one.
  std::optional<control::GainSet> finish(std::uint64_t n, Clock::time_point since,
                                         Clock::time_point now);
  /// Lockstep, in one call: drains and waits (reader waits in slices of at most 100 ms, until
  /// stop()) and finishes. For a consumer that holds no lock while it waits.
  template <class Stop>
  std::optional<control::GainSet> wait_and_select(std::uint64_t n, Stop stop) {
    const auto since = Clock::now();
    wait_for_period(n, since, stop, [this] { reader_.wait(std::chrono::milliseconds(100)); });
    return finish(n, since, Clock::now());
  }
  /// The wait of wait_and_select without the finish: drains until period n is complete or
  /// given up on (keep_waiting) or stop(); wait() blocks up to 100 ms on reader() (a consumer
  /// that holds a lock releases it there).
  template <class Stop, class Wait>
  void wait_for_period(std::uint64_t n, Clock::time_point since, Stop stop, Wait wait) {
    for (;;) {
      drain();
      if (stop() || !keep_waiting(n, since, Clock::now())) return;
      wait();
    }
  }
  /// Realtime: the feasible message with the newest state_seq (GainsBook::take_newest).
  std::optional<control::GainSet> take_newest();

  /// Set when the optimiser was lost, cleared when it came back (for health texts).
  bool lost() const { return lost_; }
  std::uint64_t late_periods() const { return late_periods_; }
  std::uint64_t slow_periods() const { return slow_periods_; }

 private:
  const config::Scenario& s_;
  int instances_;
  lockstep::GainsSchedule schedule_;
  Clock::duration timeout_;
  lockstep::GainsBook book_;
  dds::Reader<uvms::Gains> reader_;
  PeerLiveness optimizers_;
  bool lost_ = false;
  std::uint64_t lost_period_ = 0;
  std::map<std::uint64_t, std::uint64_t> changes_at_solve_;  // period -> optimizers_.changes()
  std::uint64_t late_periods_ = 0, slow_periods_ = 0;
};

}  // namespace uvms::node

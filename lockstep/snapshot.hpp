#pragma once
// What an optimiser instance solves on (DESIGN.md sections 3 and 7): the snapshot of one state,
// assembled from its three parts (uvms/state, uvms/reference, uvms/estimate of that state),
// which arrive separately over DDS and together in the in-process harness. Lockstep solves the
// snapshots of the solve steps n P, in order; realtime the newest complete one.

#include <cstdint>
#include <map>
#include <optional>

#include "config/scenario.hpp"
#include "lockstep/gains.hpp"
#include "optimizer/evaluation.hpp"

namespace uvms::lockstep {

using model::Vec12;

class SnapshotAssembler {
 public:
  /// lockstep: only the solve steps of `schedule` are wanted; realtime: every state.
  SnapshotAssembler(const config::Scenario& s, const GainsSchedule& schedule, bool lockstep);

  /// The parts of state `seq` (q coordinates); each is ignored unless wanted(seq).
  void add_state(std::uint64_t seq, std::int64_t t_ns, const Vec12& q, const Vec12& dq);
  void add_reference(std::uint64_t seq, const Vec12& q_d, const Vec12& dq_d, const Vec12& ddq_d);
  void add_estimate(std::uint64_t seq, const Vec12& tau_c);

  /// The newest complete snapshot not solved yet; it and every older one are dropped
  /// (catching up after a restart or a slow solve).
  std::optional<opt::Snapshot> take();
  /// Marks `seq` solved: nothing at or before it is wanted again.
  void solved(std::uint64_t seq);
  bool wanted(std::uint64_t seq) const;

 private:
  struct Partial {
    opt::Snapshot snap;
    bool state = false, reference = false, estimate = false;
    bool complete() const { return state && reference && estimate; }
  };
  Partial& slot(std::uint64_t seq);

  config::ControlLaw law_;
  opt::SnapshotNoise noise_;
  GainsSchedule schedule_;
  bool lockstep_;
  bool solved_any_ = false;
  std::uint64_t last_solved_ = 0;
  std::map<std::uint64_t, Partial> partial_;
};

}  // namespace uvms::lockstep

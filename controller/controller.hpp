#pragma once
// The controller's per-state computation, shared by uvms-controller and the in-process
// harness so both produce the same numbers: state k (+ estimate k-1) -> reference k and
// command k, with the gains in use and the run's statistics.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "controller/laws.hpp"
#include "controller/reference.hpp"
#include "model/model.hpp"

namespace uvms::control {

/// Statistics of a run as the controller sees it.
struct ControllerStats {
  std::uint64_t steps = 0;
  std::uint64_t skipped_steps = 0;  ///< realtime: states not answered (skip())
  std::uint64_t gains_updates = 0;   ///< gain sets switched to
  std::uint64_t gains_rejected = 0;  ///< offered sets that failed validation or were stale
  std::uint64_t saturated_steps = 0;
  std::uint64_t invalid_steps = 0;  ///< a non-finite input: zero thrust sent
  std::uint64_t no_estimate_steps = 0;
  double ee_sq_sum = 0, ee_max = 0, ee_last = 0;  ///< |true FK - path point| (m)
  /// max of the ee error from the first disturbance step on (m); 0 without steps.
  double ee_max_after_step = 0;
  double ee_rms() const;
  /// gamma of every gain set applied (the default one first); reserved at construction, so a
  /// switch never allocates: beyond kMaxGammaSets sets only gamma_max follows.
  static constexpr std::size_t kMaxGammaSets = 8192;
  std::vector<double> gammas;
  double gamma_max = 0;
  /// Median of `gammas` (0 if empty).
  double gamma_p50() const;
  /// Distribution of LawOutput::hinf_share over the valid steps: a fixed histogram of
  /// kShareBins bins on [0, 1] (no allocation per step), and the exact max.
  static constexpr std::size_t kShareBins = 10000;
  std::vector<std::uint32_t> share_hist;
  std::uint64_t share_n = 0;
  double share_max = 0;
  /// The q-quantile (0..1) of hinf_share, to the bin's upper edge (1e-4); 0 if no steps.
  double share_quantile(double q) const;
};

class Controller {
 public:
  /// From state 0 (q0): the reference generator, the law and the default gains. `nominal`
  /// must outlive this. dt: control period (s).
  Controller(const model::Model& nominal, const config::Scenario& s, const Vec12& q0, double dt);

  /// State k at t = k dt: reference k and command k. estimate: estimate k-1 (q coordinates),
  /// or nullptr when there is none (k = 0, or the observer is gone). ee_position: the
  /// end-effector position the plant reported with state k (for the error statistics).
  const LawOutput& step(std::uint64_t k, const Vec12& q, const Vec12& dq, const Vec12* estimate,
                        const model::Vec3& ee_position);

  /// Step k is not answered (realtime: the loop took a newer state): the reference still
  /// passes through it, since it integrates one dt per step (controller/reference.hpp).
  /// Call it for every skipped k, in order, before the step() that follows them.
  void skip(std::uint64_t k);

  /// Offers a gain set from the optimiser, to be used from step `switch_step` on (lockstep:
  /// its state_seq + gains.delay_steps; realtime: the next step). It is accepted only if the
  /// law takes optimised gains, every value is finite and within the `gains` bounds, every
  /// X_i is positive definite, and it is newer (seq) than the set in use or pending. Returns
  /// nullopt if accepted, else the reason (counted in stats().gains_rejected).
  std::optional<std::string> offer_gains(GainSet g, std::uint64_t switch_step);

  const ReferenceSample& reference() const { return reference_.last(); }
  const ReferenceGenerator& generator() const { return reference_; }
  const ControlLaw& law() const { return law_; }
  const ControllerStats& stats() const { return stats_; }
  double dt() const { return dt_; }

 private:
  ReferenceGenerator reference_;
  ControlLaw law_;
  config::GainsSection bounds_;
  std::optional<GainSet> pending_;
  std::uint64_t pending_step_ = 0;
  LawInput input_;
  void record_gamma(double gamma);
  ControllerStats stats_;
  double dt_;
  double first_step_t_ = -1;  ///< time of the first disturbance step (s); < 0: none
};

}  // namespace uvms::control

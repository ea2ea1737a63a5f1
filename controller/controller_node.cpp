// uvms-controller: the control laws as a DDS node (DESIGN.md sections 3 and 6).
//
//   reads  uvms/state (every sample), uvms/estimate (every sample)
//   writes uvms/command (state_seq = the state it answers), uvms/reference, uvms/health
//
// lockstep: answers every state k in order, with estimate k-1 (the observer runs in parallel,
//   one sample behind); it waits for that estimate up to dds.liveness_timeout_s (wall clock),
//   then runs degraded with tau_c = 0 (counted; the run is no longer deterministic) and
//   takes estimates again as soon as they come back.
// realtime: a fixed-rate loop (absolute deadlines, next += period) on the newest state and
//   the newest estimate; deadline misses are counted.
// Gains (optimizer.instances > 0 and a law that takes optimised gains; controller/
//   gains_selection.hpp): lockstep: at step n P + D wait (optimizer.timeout_s, wall clock) for
//   every instance's message of period n and switch to the selected one; a late optimiser
//   leaves the current gains in use (degraded: the period counts as a degraded step) and is
//   polled without waiting until its messages come again. realtime: the selected newest
//   message from the next step on. With no instances every message received is offered and
//   switched in at its state_seq + D, nobody waits.
// Both use control::Controller, as the in-process harness does.
#include <algorithm>
#include <cmath>
#include <array>
#include <chrono>
#include <optional>
#include <thread>

#include "controller/controller.hpp"
#include "controller/gains_selection.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "dds/gains_message.hpp"
#include "dds/node.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "plant/plant.hpp"

using namespace std::chrono_literals;
namespace ud = uvms::dds;
using uvms::dds::seconds;
using uvms::dds::vec12;
using uvms::model::Vec12;
using Clock = std::chrono::steady_clock;

namespace {

// The last estimates by state_seq (the observer may be a sample ahead of the one we need).
class EstimateRing {
 public:
  void put(std::uint64_t seq, const Vec12& tau_c) {
    auto& e = slots_[seq % slots_.size()];
    e.seq = seq;
    e.tau_c = tau_c;
    e.valid = true;
    newest_ = std::max(newest_, seq);
    any_ = true;
  }
  const Vec12* find(std::uint64_t seq) const {
    const auto& e = slots_[seq % slots_.size()];
    return e.valid && e.seq == seq ? &e.tau_c : nullptr;
  }
  const Vec12* newest() const { return any_ ? find(newest_) : nullptr; }
  std::uint64_t newest_seq() const { return newest_; }

 private:
  struct Slot {
    std::uint64_t seq = 0;
    Vec12 tau_c = Vec12::Zero();
    bool valid = false;
  };
  std::array<Slot, 64> slots_{};
  std::uint64_t newest_ = 0;
  bool any_ = false;
};

class ControllerNode {
 public:
  explicit ControllerNode(ud::NodeRuntime& rt)
      : rt_(rt),
        s_(rt.scenario()),
        truth_(uvms::model::load_model_params(s_)),
        nominal_(uvms::model::nominal_params(truth_, s_)),
        dt_(static_cast<double>(uvms::plant::plant_options(s_.plant).dt_ns) * 1e-9),
        uses_estimate_(uvms::control::law_traits(s_.controller.law).uses_estimate),
        // The plant's last state (t = duration) is not answered: the run's steps are 0..N-1.
        last_step_(static_cast<std::uint64_t>(std::llround(s_.duration_s / dt_))),
        schedule_(uvms::control::gains_schedule(s_)),
        instances_(uvms::control::gains_instances(s_)),
        book_(instances_),
        gains_(rt.participant(), ud::topics::kGains, ud::topics::kGains.reader_all_profile),
        commands_(rt.participant(), ud::topics::kCommand),
        references_(rt.participant(), ud::topics::kReference) {
    cmd_.vehicle(s_.vehicle);
    cmd_.law(static_cast<uvms::ControlLaw>(static_cast<int>(s_.controller.law)));
    ref_.vehicle(s_.vehicle);
    // Only laws that use the estimate subscribe to it: an undrained KEEP_ALL reader would
    // stall the observer's reliable writer.
    if (uses_estimate_) {
      estimates_.emplace(rt.participant(), ud::topics::kEstimate,
                         ud::topics::kEstimate.reader_all_profile);
    }
  }

  int run() {
    const auto discovery = seconds(s_.dds.discovery_timeout_s);
    // Command 0 and estimate 0 must not be lost (VOLATILE streams): wait for the peers, give
    // their side of the match a moment, and only then subscribe to uvms/state, which is what
    // the plant waits for before it publishes state 0.
    // The plant and the recorder read commands, the recorder references.
    const auto recorders = uvms::config::recorders_in_graph(s_);
    if (estimates_) estimates_->wait_for_writers(1, discovery);
    commands_.wait_for_readers(1 + recorders, discovery);
    if (recorders > 0) references_.wait_for_readers(recorders, discovery);
    std::this_thread::sleep_for(200ms);
    states_.emplace(rt_.participant(), ud::topics::kState, ud::topics::kState.reader_all_profile);
    rt_.health().set_state(uvms::NODE_RUNNING, "waiting for uvms/state");
    if (s_.clock == uvms::config::Clock::kLockstep) {
      lockstep();
    } else {
      realtime();
    }
    commands_.wait_for_acknowledgments(1s);
    references_.wait_for_acknowledgments(1s);
    write_metrics();
    rt_.results_ready(0);  // before the endpoints are deleted
    return 0;
  }

 private:
  void drain_estimates() {
    if (!estimates_) return;
    estimates_->take_all([&](const uvms::Estimate& e) {
      if (e.vehicle() == s_.vehicle) ring_.put(e.state_seq(), vec12(e.tau_c()));
    });
  }

  // Estimate k-1 for state k, waiting on the wall clock; nullptr = none (degraded).
  const Vec12* estimate_for(std::uint64_t k) {
    if (!uses_estimate_ || k == 0) return nullptr;
    // Once lost, only poll (waiting would make the controller slower than the degraded plant);
    // the first wait is half the liveness timeout so the answer still beats the plant's.
    const auto deadline = Clock::now() + (estimate_lost_ ? Clock::duration::zero()
                                                         : seconds(0.5 * s_.dds.liveness_timeout_s));
    for (;;) {
      drain_estimates();
      if (const Vec12* e = ring_.find(k - 1)) {
        if (estimate_lost_) {
          estimate_lost_ = false;
          rt_.health().set_state(uvms::NODE_RUNNING, "estimates back");
        }
        return e;
      }
      const auto now = Clock::now();
      if (now >= deadline || rt_.stop_requested()) break;
      estimates_->wait(std::min<Clock::duration>(deadline - now, 100ms));
    }
    if (!estimate_lost_) {
      estimate_lost_ = true;
      rt_.health().set_state(uvms::NODE_DEGRADED, "no uvms/estimate: running with tau_c = 0");
    }
    ++degraded_steps_;
    rt_.health().stale_inputs = degraded_steps_;
    return nullptr;
  }

  // Without optimiser instances: offers every gains message received to the controller
  // (validation, switch at state_seq + D in lockstep, next step in realtime).
  void take_gains(std::uint64_t k) {
    gains_.take_all([&](const uvms::Gains& m) {
      if (m.vehicle() != s_.vehicle || !controller_ || !controller_->law().traits().optimised) {
        return;  // smc, pid and hinf_kleinman run on fixed gains
      }
      const uvms::control::GainSet g = ud::from_message(m);
      const std::uint64_t at =
          s_.clock == uvms::config::Clock::kLockstep
              ? m.state_seq() + static_cast<std::uint64_t>(s_.gains.delay_steps)
              : k + 1;
      if (controller_->offer_gains(g, std::max(at, k + 1))) {
        rt_.health().rejected_samples = controller_->stats().gains_rejected;
      }
    });
  }

  void drain_gains() {
    gains_.take_all([&](const uvms::Gains& m) {
      if (m.vehicle() != s_.vehicle) return;
      const uvms::control::GainSet g = ud::from_message(m);
      if (optimizer_lost_ && g.period >= lost_period_) {
        optimizer_lost_ = false;  // it is back: wait for it again from the next switch on
        rt_.health().set_state(uvms::NODE_RUNNING, "optimiser gains back");
      }
      book_.add(g);
    });
  }

  void offer(const uvms::control::GainSet& g, std::uint64_t at) {
    if (controller_->offer_gains(g, at)) {
      rt_.health().rejected_samples = controller_->stats().gains_rejected;
    }
  }

  // With optimiser instances: the gains that switch in at step k (DESIGN.md section 3).
  void select_gains(std::uint64_t k) {
    if (s_.clock == uvms::config::Clock::kRealtime) {
      drain_gains();
      if (const auto g = book_.take_newest()) offer(*g, k + 1);
      return;
    }
    const auto n = schedule_.period_switching_at(k);
    if (!n) return;
    const auto deadline =
        Clock::now() + (optimizer_lost_ ? Clock::duration::zero() : seconds(s_.optimizer.timeout_s));
    for (;;) {
      drain_gains();
      if (book_.complete(*n)) break;
      const auto now = Clock::now();
      if (now >= deadline || rt_.stop_requested()) break;
      gains_.wait(std::min<Clock::duration>(deadline - now, 100ms));
    }
    if (!book_.complete(*n)) {
      ++degraded_steps_;
      ++gains_late_;
      rt_.health().stale_inputs = degraded_steps_;
      if (!optimizer_lost_) {
        optimizer_lost_ = true;
        lost_period_ = *n;
        rt_.health().set_state(uvms::NODE_DEGRADED,
                               "no optimiser gains for period " + std::to_string(*n) +
                                   ": keeping the gains in use");
      }
    }
    if (const auto g = book_.select_period(*n)) offer(*g, k);
    book_.forget_before(*n + 1);
  }

  void answer(const uvms::State& st, const Vec12* estimate) {
    if (!controller_) controller_.emplace(nominal_, s_, vec12(st.q()), dt_);
    if (instances_ > 0) {
      select_gains(st.seq());
    } else {
      take_gains(st.seq());
    }
    const uvms::model::Vec3 ee(st.ee_pose()[0], st.ee_pose()[1], st.ee_pose()[2]);
    const auto& out =
        controller_->step(st.seq(), vec12(st.q()), vec12(st.dq()), estimate, ee);
    const auto& r = controller_->reference();
    ref_.seq(st.seq());
    ref_.state_seq(st.seq());
    ref_.t_ns(st.t_ns());
    for (std::size_t i = 0; i < 12; ++i) {
      const int j = static_cast<int>(i);
      ref_.q_d()[i] = r.q_d(j);
      ref_.dq_d()[i] = r.dq_d(j);
      ref_.ddq_d()[i] = r.ddq_d(j);
      cmd_.tau()[i] = out.tau_body(j);
    }
    for (std::size_t i = 0; i < 3; ++i) ref_.ee_d()[i] = r.ee_d(static_cast<int>(i));
    references_.write(ref_);
    std::uint32_t flags = 0;
    if (out.saturated) flags |= uvms::kCommandSaturated;
    if (uses_estimate_ && estimate == nullptr && st.seq() > 0) {
      flags |= uvms::kCommandDegraded | uvms::kCommandNoEstimate;
    }
    cmd_.seq(st.seq());
    cmd_.state_seq(st.seq());
    cmd_.t_ns(st.t_ns());
    cmd_.flags(flags);
    cmd_.gains_seq(controller_->law().gains().seq);
    cmd_.gains_instance(controller_->law().gains().instance);
    commands_.write(cmd_);
    rt_.health().set_progress(st.t_ns(), st.seq());
  }

  void lockstep() {
    uvms::State st;
    while (!rt_.stop_requested()) {
      const auto w = states_->wait(seconds(s_.dds.liveness_timeout_s));
      if (w == ud::WaitResult::kShutdown) break;
      if (w == ud::WaitResult::kTimeout) continue;  // the plant is slow or gone: keep waiting
      while (!rt_.stop_requested() && states_->take_next(st)) {
        if (st.vehicle() != s_.vehicle || st.seq() >= last_step_) continue;
        answer(st, estimate_for(st.seq()));
      }
    }
  }

  void realtime() {
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / s_.controller.rate_hz));
    uvms::State st, newest;
    bool have_new = false;
    std::uint64_t answered = 0;
    bool answered_any = false;
    auto next = Clock::now();
    while (!rt_.stop_requested()) {
      while (states_->take_next(st)) {
        if (st.vehicle() != s_.vehicle || st.seq() >= last_step_) continue;
        newest = st;
        have_new = true;
      }
      if (have_new && (!answered_any || newest.seq() > answered)) {
        drain_estimates();
        const Vec12* e = uses_estimate_ ? ring_.newest() : nullptr;
        // An estimate older than the liveness timeout is a dead observer's: tau_c = 0.
        const auto max_age = static_cast<std::uint64_t>(std::llround(s_.dds.liveness_timeout_s / dt_));
        if (e != nullptr && ring_.newest_seq() + max_age < newest.seq()) e = nullptr;
        if (uses_estimate_ && newest.seq() > 0) {
          if (e == nullptr) {
            ++degraded_steps_;
            rt_.health().stale_inputs = degraded_steps_;
            if (!estimate_lost_) {
              estimate_lost_ = true;
              rt_.health().set_state(uvms::NODE_DEGRADED, "no uvms/estimate: running with tau_c = 0");
            }
          } else if (estimate_lost_) {
            estimate_lost_ = false;
            rt_.health().set_state(uvms::NODE_RUNNING, "estimates back");
          }
        }
        answer(newest, e);
        answered = newest.seq();
        answered_any = true;
        have_new = false;
      }
      // Answer a state as soon as it arrives; the period is the deadline, not a sleep.
      const auto now = Clock::now();
      if (now >= next) {
        next += period;
        if (now > next + period) {  // a whole period late: count it and do not try to catch up
          ++deadline_misses_;
          rt_.health().deadline_misses = deadline_misses_;
          next = now + period;
        }
      }
      states_->wait(std::max<Clock::duration>(next - Clock::now(), Clock::duration::zero()));
    }
  }

  void write_metrics() {
    rt_.metrics()["published"] = {{"uvms/command", commands_.written()},
                                  {"uvms/reference", references_.written()}};
    auto& sum = rt_.metrics()["summary"];
    sum["law"] = std::string(uvms::config::enum_name(s_.controller.law));
    sum["degraded_steps"] = degraded_steps_;
    sum["deadline_misses"] = deadline_misses_;
    sum["gains_updates"] = controller_ ? controller_->stats().gains_updates : 0;
    if (controller_) {
      const auto& c = controller_->stats();
      sum["ee_error_rms_m"] = c.ee_rms();
      sum["ee_error_final_m"] = c.ee_last;
      sum["ee_error_max_m"] = c.ee_max;
      sum["saturated_steps"] = c.saturated_steps;
      // Over the gain sets applied; smc and pid use no gains, so they have no gamma.
      const auto traits = controller_->law().traits();
      if (traits.uses_hinf || traits.optimised) {
        sum["gamma"] = {{"p50", c.gamma_p50()}, {"max", c.gamma_max}};
      } else {
        sum["gamma"] = nullptr;
      }
      sum["deterministic"] = degraded_steps_ == 0 && s_.clock == uvms::config::Clock::kLockstep;
      auto& m = rt_.metrics()["controller"];
      m["steps"] = c.steps;
      m["gains_rejected"] = c.gains_rejected;
      m["gains_late_periods"] = gains_late_;
      m["invalid_steps"] = c.invalid_steps;
      m["static_torque_margin_min"] = controller_->generator().stats().min_static_torque_margin;
      m["static_torque_margin_joint"] = controller_->generator().stats().min_margin_joint + 1;
      m["reference_max_clik_error_m"] = controller_->generator().stats().max_ee_error;
    } else {
      sum["deterministic"] = false;
    }
  }

  ud::NodeRuntime& rt_;
  const uvms::config::Scenario& s_;
  uvms::model::ModelParams truth_;
  uvms::model::Model nominal_;
  double dt_;
  bool uses_estimate_;
  std::uint64_t last_step_;
  uvms::control::GainsSchedule schedule_;
  int instances_;
  uvms::control::GainsBook book_;
  bool optimizer_lost_ = false;
  std::uint64_t lost_period_ = 0, gains_late_ = 0;
  std::optional<ud::Reader<uvms::Estimate>> estimates_;
  ud::Reader<uvms::Gains> gains_;
  std::optional<ud::Reader<uvms::State>> states_;  // created once the other peers matched
  ud::Writer<uvms::Command> commands_;
  ud::Writer<uvms::Reference> references_;
  std::optional<uvms::control::Controller> controller_;
  EstimateRing ring_;
  uvms::Command cmd_;
  uvms::Reference ref_;
  bool estimate_lost_ = false;
  std::uint64_t degraded_steps_ = 0, deadline_misses_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  return ud::run_node(argc, argv,
                      {.name = "controller",
                       .about = "uvms-controller: control laws (uvms/state + uvms/estimate -> "
                                "uvms/command, uvms/reference)"},
                      [](ud::NodeRuntime& rt) { return ControllerNode(rt).run(); });
}

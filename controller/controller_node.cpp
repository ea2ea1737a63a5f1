// uvms-controller: the control laws as a DDS node (DESIGN.md sections 3 and 6).
//
//   reads  uvms/state (every sample), uvms/estimate (every sample)
//   writes uvms/command (state_seq = the state it answers), uvms/reference, uvms/health
//
// lockstep: answers every state k in order, with estimate k-1 (the observer runs in parallel,
//   one sample behind), on the DDS receive thread when that estimate (and any gains due) are
//   already here, else from the main thread; it waits for that estimate up to half of
//   dds.liveness_timeout_s (wall clock),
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
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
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
    rt_.health().set_state(uvms::NODE_RUNNING, "waiting for uvms/state");
    if (s_.clock == uvms::config::Clock::kLockstep) {
      states_.emplace(
          rt_.participant(), ud::topics::kState,
          std::function<void(const uvms::State&)>([this](const uvms::State& st) { on_state(st); }),
          ud::topics::kState.reader_all_profile);
      lockstep();
    } else {
      states_.emplace(rt_.participant(), ud::topics::kState, ud::topics::kState.reader_all_profile);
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

  // How long state k may wait for estimate k-1: once lost, not at all (waiting would make the
  // controller slower than the degraded plant); otherwise half the liveness timeout, so the
  // answer still beats the plant's.
  Clock::time_point estimate_deadline() const {
    return Clock::now() + (estimate_lost_ ? Clock::duration::zero()
                                          : std::chrono::duration_cast<Clock::duration>(
                                                seconds(0.5 * s_.dds.liveness_timeout_s)));
  }

  // Estimate k-1 for state k, waiting until deadline (wall clock); nullptr = none (degraded).
  const Vec12* estimate_for(std::uint64_t k, Clock::time_point deadline) {
    if (!uses_estimate_ || k == 0) return nullptr;
    for (;;) {
      const Vec12* e = ring_.find(k - 1);  // often already taken (inputs_ready)
      if (e == nullptr) {
        drain_estimates();
        e = ring_.find(k - 1);
      }
      if (e != nullptr) {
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

  // How long step k may wait for the optimiser's gains: once lost, not at all.
  Clock::time_point gains_deadline() const {
    return Clock::now() +
           (optimizer_lost_
                ? Clock::duration::zero()
                : std::chrono::duration_cast<Clock::duration>(seconds(s_.optimizer.timeout_s)));
  }

  // With optimiser instances: the gains that switch in at step k (DESIGN.md section 3),
  // waiting for them until deadline in lockstep.
  void select_gains(std::uint64_t k, Clock::time_point deadline) {
    if (s_.clock == uvms::config::Clock::kRealtime) {
      drain_gains();
      if (const auto g = book_.take_newest()) offer(*g, k + 1);
      return;
    }
    const auto n = schedule_.period_switching_at(k);
    if (!n) return;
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
        rt_.health().set_state(
            uvms::NODE_DEGRADED,
            "no optimiser gains for period " + std::to_string(*n) + ": keeping the gains in use");
      }
    }
    if (const auto g = book_.select_period(*n)) offer(*g, k);
    book_.forget_before(*n + 1);
  }

  void answer(const uvms::State& st, const Vec12* estimate,
              Clock::time_point gains_by = Clock::time_point::min()) {
    if (!controller_) controller_.emplace(nominal_, s_, vec12(st.q()), dt_);
    if (instances_ > 0) {
      select_gains(st.seq(), gains_by);
    } else {
      take_gains(st.seq());
    }
    const uvms::model::Vec3 ee(st.ee_pose()[0], st.ee_pose()[1], st.ee_pose()[2]);
    const auto& out = controller_->step(st.seq(), vec12(st.q()), vec12(st.dq()), estimate, ee);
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
    references_.write(ref_);  // after the command: the plant waits for that one
    rt_.health().set_progress(st.t_ns(), st.seq());
  }

  // Lockstep, fast path: state k is answered on the DDS receive thread as it arrives when
  // its inputs are already here (estimate k-1, the gains switching at k), which saves the
  // controller a thread hand-off per step (bench/README.md). Otherwise it is queued and the
  // main thread waits for them (until estimate_deadline, then gains_deadline), never holding
  // mu_ while it waits, so the receive thread keeps taking the estimates and gains. Lock order: a
  // reader's Fast DDS lock (the callback runs under it), then mu_, then the writers'; the main
  // thread takes mu_ and the writers only, never the state reader. Both paths answer in state
  // order.
  void on_state(const uvms::State& st) {
    std::lock_guard lk(mu_);
    if (closed_ || rt_.stop_requested()) return;
    if (st.vehicle() != s_.vehicle || st.seq() >= last_step_) return;
    if (queue_.empty() && inputs_ready(st.seq())) {
      answer(st, estimate_for(st.seq(), Clock::now()), Clock::now());
      return;
    }
    queue_.push_back(st);
    queue_cv_.notify_one();
  }

  // True if answering state k would not wait (under mu_): estimate k-1 and the gains
  // switching at k are here, or the node has stopped waiting for them (lost).
  bool inputs_ready(std::uint64_t k) {
    if (uses_estimate_ && k > 0 && !estimate_lost_) {
      drain_estimates();
      if (ring_.find(k - 1) == nullptr) return false;
    }
    if (instances_ > 0 && !optimizer_lost_) {
      if (const auto n = schedule_.period_switching_at(k)) {
        drain_gains();
        if (!book_.complete(*n)) return false;
      }
    }
    return true;
  }

  // Until ready() (called under mu_), stop or `by`, waiting on `reader` without mu_.
  template <class R, class Ready>
  void wait_unlocked(std::unique_lock<std::mutex>& lk, Clock::time_point by, R& reader,
                     Ready ready) {
    while (!rt_.stop_requested() && !ready()) {
      const auto now = Clock::now();
      if (now >= by) return;
      lk.unlock();
      reader.wait(std::min<Clock::duration>(by - now, 100ms));
      lk.lock();
    }
  }

  void lockstep() {
    std::unique_lock lk(mu_);
    while (!rt_.stop_requested()) {
      queue_cv_.wait_for(lk, 100ms, [&] { return !queue_.empty() || rt_.stop_requested(); });
      if (queue_.empty()) continue;
      const uvms::State st = queue_.front();
      const std::uint64_t k = st.seq();
      // Wait for estimate k-1, then for the gains due at k.
      if (uses_estimate_ && k > 0 && !estimate_lost_) {
        wait_unlocked(lk, estimate_deadline(), *estimates_, [&] {
          drain_estimates();
          return ring_.find(k - 1) != nullptr;
        });
      }
      const Vec12* e = estimate_for(k, Clock::now());
      // e points into ring_, which the receive thread refills meanwhile: copy it.
      const std::optional<Vec12> estimate = e ? std::optional<Vec12>(*e) : std::nullopt;
      const auto n = schedule_.period_switching_at(k);
      if (instances_ > 0 && !optimizer_lost_ && n) {
        wait_unlocked(lk, gains_deadline(), gains_, [&] {
          drain_gains();
          return book_.complete(*n);
        });
      }
      answer(st, estimate ? &*estimate : nullptr, Clock::now());
      queue_.pop_front();
      // States queued meanwhile: answer those whose inputs are here at once.
      while (!queue_.empty() && inputs_ready(queue_.front().seq())) {
        const uvms::State next = queue_.front();
        answer(next, estimate_for(next.seq(), Clock::now()), Clock::now());
        queue_.pop_front();
      }
    }
    closed_ = true;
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
        const auto max_age =
            static_cast<std::uint64_t>(std::llround(s_.dds.liveness_timeout_s / dt_));
        if (e != nullptr && ring_.newest_seq() + max_age < newest.seq()) e = nullptr;
        if (uses_estimate_ && newest.seq() > 0) {
          if (e == nullptr) {
            ++degraded_steps_;
            rt_.health().stale_inputs = degraded_steps_;
            if (!estimate_lost_) {
              estimate_lost_ = true;
              rt_.health().set_state(uvms::NODE_DEGRADED,
                                     "no uvms/estimate: running with tau_c = 0");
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
      sum["ee_error_max_after_step_m"] = c.ee_max_after_step;
      sum["saturated_steps"] = c.saturated_steps;
      sum["hinf_torque_share"] = {{"p50", c.share_quantile(0.5)},
                                  {"p99", c.share_quantile(0.99)},
                                  {"max", c.share_max}};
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
  ud::Writer<uvms::Command> commands_;
  ud::Writer<uvms::Reference> references_;
  std::optional<uvms::control::Controller> controller_;
  EstimateRing ring_;
  uvms::Command cmd_;
  uvms::Reference ref_;
  bool estimate_lost_ = false;
  std::uint64_t degraded_steps_ = 0, deadline_misses_ = 0;
  // Lockstep: the receive thread's answers and the main thread's queue (on_state).
  std::mutex mu_;
  std::condition_variable queue_cv_;
  std::deque<uvms::State> queue_;
  bool closed_ = false;
  // Last: deleted first, so its callback never sees the members above gone.
  std::optional<ud::Reader<uvms::State>> states_;  // created once the other peers matched
};

}  // namespace

int main(int argc, char** argv) {
  return ud::run_node(argc, argv,
                      {.name = "controller",
                       .about = "uvms-controller: control laws (uvms/state + uvms/estimate -> "
                                "uvms/command, uvms/reference)"},
                      [](ud::NodeRuntime& rt) { return ControllerNode(rt).run(); });
}

// uvms-controller: the control laws as a DDS node (DESIGN.md sections 3 and 6).
//
//   reads  uvms/state (every sample), uvms/estimate (every sample)
//   writes uvms/command (state_seq = the state it answers), uvms/reference, uvms/health
//
// lockstep: answers every state k in order, with estimate k-1 (the observer runs in parallel,
//   one sample behind), on the DDS receive thread when that estimate (and any gains due) are
//   already here, else from the main thread; it waits for that estimate up to half of
//   dds.liveness_timeout_s (wall clock), then runs degraded (counted; the run is no longer
//   deterministic) on the last valid estimate while it is younger than the liveness timeout in
//   states, then with tau_c = 0, and takes estimates again as soon as they come back.
// realtime: a fixed-rate loop on absolute deadlines at realtime.controller_phase_us after the
//   plant's tick (node/rate_loop.hpp): the newest state, waited for up to
//   realtime.input_wait_us, with estimate k-1 (else the newest older one); overruns, late
//   wake-ups and late inputs are counted.
// Gains (optimizer.instances > 0 and a law that takes optimised gains; lockstep/
//   gains.hpp, node/gains_follower.hpp): lockstep: at step n P + D wait for every
//   instance's message of period n and switch to the selected one, for as long as every
//   optimiser's health heartbeats say it is alive and the same process (a slow solve is not a
//   dead optimiser), else up to optimizer.timeout_s; a lost optimiser leaves the current gains in use (degraded: the
//   period counts as a degraded step) and is polled without waiting until its messages come
//   again. realtime: the selected newest message from the next step on. With no instances
//   every message received is offered and switched in at its state_seq + D, nobody waits.
// Both use control::Controller and the step protocol's rules (lockstep/protocol.hpp: the
// estimate k-1 rule, tau_c = 0 without one, the command's status flags; a command the law could
// not compute is flagged kCommandInvalid and the plant applies its safe command), as the
// in-process harness does. Every sample passes the node's gates first (node/intake.hpp):
// non-finite, out-of-range and foreign samples never reach the controller (metrics "rejected").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>

#include "controller/controller.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "node/gains_follower.hpp"
#include "node/gains_message.hpp"
#include "node/node.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "lockstep/gains.hpp"
#include "lockstep/protocol.hpp"
#include "plant/plant.hpp"

using namespace std::chrono_literals;
namespace ud = uvms::dds;
namespace un = uvms::node;
using uvms::dds::seconds;
using uvms::dds::vec12;
using uvms::model::Vec12;
using Clock = std::chrono::steady_clock;

namespace {

class ControllerNode {
 public:
  explicit ControllerNode(un::NodeRuntime& rt)
      : rt_(rt),
        s_(rt.scenario()),
        truth_(uvms::model::load_model_params(s_)),
        nominal_(uvms::model::nominal_params(truth_, s_)),
        dt_(static_cast<double>(uvms::plant::plant_options(s_.plant).dt_ns) * 1e-9),
        uses_estimate_(uvms::control::law_traits(s_.controller.law).uses_estimate),
        // The plant's last state (t = duration) is not answered: the run's steps are 0..N-1.
        last_step_(uvms::lockstep::run_steps(s_)),
        instances_(uvms::lockstep::gains_instances(s_)),
        estimate_max_age_(
            static_cast<std::uint64_t>(std::llround(s_.dds.liveness_timeout_s / dt_))),
        gains_(s_, rt.participant(), rt.intake().gate(ud::topics::kGains),
               rt.intake().gate(ud::topics::kHealth)),
        commands_(rt.participant(), ud::topics::kCommand, {}, un::stream_deadline(s_)),
        references_(rt.participant(), ud::topics::kReference) {
    cmd_.vehicle(s_.vehicle);
    cmd_.law(static_cast<uvms::ControlLaw>(static_cast<int>(s_.controller.law)));
    ref_.vehicle(s_.vehicle);
    // Only laws that use the estimate subscribe to it: an undrained KEEP_ALL reader would
    // stall the observer's reliable writer.
    if (uses_estimate_) {
      estimates_.emplace(rt.participant(), ud::topics::kEstimate,
                         ud::topics::kEstimate.reader_all_profile, un::stream_deadline(s_),
                         rt.intake().gate(ud::topics::kEstimate));
    }
  }

  int run() {
    const auto discovery = seconds(s_.dds.discovery_timeout_s);
    // Start-up by protocol: command 0, reference 0 and estimate 0 must not be lost (VOLATILE
    // streams), so before subscribing to uvms/state (which the plant waits for before it
    // publishes state 0) our estimate reader matches the observer's writer and our writers
    // match the readers that exist before us: the plant's and the recorders' (uvms-compose
    // starts the optimisers after us; answer() waits for their reference readers before
    // reference 0).
    const auto recorders = uvms::config::recorders_in_graph(s_);
    if (estimates_) estimates_->wait_for_writers(1, discovery);
    commands_.wait_for_readers(1 + recorders, discovery);
    if (recorders > 0) references_.wait_for_readers(recorders, discovery);
    rt_.health().set_state(uvms::NODE_RUNNING, "waiting for uvms/state");
    if (s_.clock == uvms::config::Clock::kLockstep) {
      states_.emplace(
          rt_.participant(), ud::topics::kState,
          std::function<void(const uvms::State&)>([this](const uvms::State& st) { on_state(st); }),
          ud::topics::kState.reader_all_profile, ud::EndpointOptions{},
          rt_.intake().gate(ud::topics::kState));
      lockstep();
    } else {
      states_.emplace(rt_.participant(), ud::topics::kState, ud::topics::kState.reader_all_profile,
                      un::stream_deadline(s_), rt_.intake().gate(ud::topics::kState));
      realtime();
    }
    // The recorder hears the last samples (the liveness timeout, as the plant waits: a
    // loaded recorder, behind a fleet's real-time nodes, acknowledged 17 references too late
    // for a 1 s wait).
    const auto acks = seconds(s_.dds.liveness_timeout_s);
    commands_.wait_for_acknowledgments(acks);
    references_.wait_for_acknowledgments(acks);
    write_metrics();
    rt_.results_ready(0);  // before the endpoints are deleted
    return 0;
  }

 private:
  // Health: the samples refused so far, gains and estimates.
  void note_rejected() {
    rt_.health().rejected_samples = rt_.intake().rejected() + estimates_book_.rejected() +
                                    (controller_ ? controller_->stats().gains_rejected : 0);
  }

  void drain_estimates() {
    if (!estimates_) return;
    estimates_->take_all([&](const uvms::Estimate& e) {
      if (e.vehicle() == s_.vehicle && !estimates_book_.put(e.state_seq(), vec12(e.tau_c()))) {
        note_rejected();
      }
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

  // Estimate k-1 for state k (lockstep::EstimateBook::for_state), waiting until deadline (wall
  // clock); nullptr = none (degraded).
  const Vec12* estimate_for(std::uint64_t k, Clock::time_point deadline) {
    if (!uses_estimate_ || k == 0) return nullptr;
    for (;;) {
      const Vec12* e = estimates_book_.for_state(k);  // often already taken (inputs_ready)
      if (e == nullptr) {
        drain_estimates();
        e = estimates_book_.for_state(k);
      }
      if (e != nullptr) {
        estimate_stale_ = false;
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
    // Estimate k-1 is missing (late, or refused): the last valid one, while it is younger than
    // dds.liveness_timeout_s in states; then none, tau_c = 0 (the harness's rule too).
    const Vec12* last = estimates_book_.for_state_realtime(k, estimate_max_age_).tau_c;
    if (!estimate_lost_ || estimate_stale_ != (last != nullptr)) {
      rt_.health().set_state(uvms::NODE_DEGRADED,
                             last ? "uvms/estimate late: running on the last valid one"
                                  : "no uvms/estimate: running with tau_c = 0");
    }
    estimate_lost_ = true;
    ++degraded_steps_;
    rt_.health().stale_inputs = degraded_steps_;
    estimate_stale_ = last != nullptr;
    return last;
  }

  // Without optimiser instances: offers every gains message received to the controller
  // (validation, switch at state_seq + D in lockstep, next step in realtime).
  void take_gains(std::uint64_t k) {
    gains_.reader().take_all([&](const uvms::Gains& m) {
      if (m.vehicle() != s_.vehicle || !controller_ || !controller_->law().traits().optimised) {
        return;  // smc, pid and hinf_kleinman run on fixed gains
      }
      const uvms::control::GainSet g = un::from_message(m);
      const std::uint64_t at =
          s_.clock == uvms::config::Clock::kLockstep
              ? m.state_seq() + static_cast<std::uint64_t>(s_.gains.delay_steps)
              : k + 1;
      if (controller_->offer_gains(g, std::max(at, k + 1))) {
        note_rejected();
      }
    });
  }

  // Health follows the optimiser: degraded while it is lost, running once it is back.
  void note_optimizer_state(std::uint64_t period) {
    if (gains_.lost() == optimizer_lost_) return;
    optimizer_lost_ = gains_.lost();
    rt_.health().set_state(
        optimizer_lost_ ? uvms::NODE_DEGRADED : uvms::NODE_RUNNING,
        optimizer_lost_ ? "no optimiser gains for period " + std::to_string(period) +
                              ": keeping the gains in use"
                        : std::string("optimiser gains back"));
  }

  void offer(const uvms::control::GainSet& g, std::uint64_t at) {
    if (controller_->offer_gains(g, at)) {
      note_rejected();
    }
  }

  // With optimiser instances: the gains that switch in at step k (DESIGN.md section 3); in
  // lockstep the wait for them began at `since` (node/gains_follower.hpp).
  void select_gains(std::uint64_t k, Clock::time_point since) {
    if (s_.clock == uvms::config::Clock::kRealtime) {
      if (const auto g = gains_.take_newest()) offer(*g, k + 1);
      return;
    }
    const auto n = gains_.switching_at(k);
    if (!n) return;
    gains_.drain();
    const auto late_before = gains_.late_periods();
    const auto g = gains_.finish(*n, since, Clock::now());
    if (gains_.late_periods() != late_before) {
      ++degraded_steps_;
      rt_.health().stale_inputs = degraded_steps_;
    }
    note_optimizer_state(*n);
    if (g) offer(*g, k);
  }

  void answer(const uvms::State& st, const Vec12* estimate,
              Clock::time_point gains_since = Clock::now()) {
    if (!controller_) {
      controller_.emplace(nominal_, s_, vec12(st.q()), dt_);
      // The first state came: every reader of the graph exists (the plant waited for the
      // optimisers' state readers too). Reference 0 must reach the optimiser instances.
      references_.wait_for_readers(uvms::config::recorders_in_graph(s_) +
                                       static_cast<std::size_t>(
                                           uvms::lockstep::optimizer_readers(s_)),
                                   seconds(s_.dds.discovery_timeout_s));
    }
    gains_.on_step(st.seq());
    if (instances_ > 0) {
      select_gains(st.seq(), gains_since);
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
    const auto status = uvms::lockstep::command_status(out, uses_estimate_, estimate == nullptr, st.seq());
    std::uint32_t flags = 0;
    if (status.saturated) flags |= uvms::kCommandSaturated;
    if (status.degraded || estimate_stale_) flags |= uvms::kCommandDegraded;
    if (status.no_estimate) flags |= uvms::kCommandNoEstimate;
    if (status.invalid) flags |= uvms::kCommandInvalid;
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
  // main thread waits for them (until estimate_deadline, then while the optimisers are alive), never holding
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
    if (!controller_) return false;  // the first answer may wait for readers: main thread
    if (uses_estimate_ && k > 0 && !estimate_lost_) {
      drain_estimates();
      if (estimates_book_.for_state(k) == nullptr) return false;
    }
    if (instances_ > 0 && !gains_.lost()) {
      if (const auto n = gains_.switching_at(k)) {
        gains_.drain();
        if (!gains_.complete(*n)) return false;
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
          return estimates_book_.for_state(k) != nullptr;
        });
      }
      const Vec12* e = estimate_for(k, Clock::now());
      // e points into estimates_book_, which the receive thread refills meanwhile: copy it.
      const std::optional<Vec12> estimate = e ? std::optional<Vec12>(*e) : std::nullopt;
      const auto n = gains_.switching_at(k);
      const auto since = Clock::now();
      if (n && !gains_.lost()) {
        wait_unlocked(lk, Clock::time_point::max(), gains_.reader(), [&] {
          gains_.drain();
          return !gains_.keep_waiting(*n, since, Clock::now());
        });
      }
      answer(st, estimate ? &*estimate : nullptr, since);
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

  // The estimate for state k in realtime: estimate k-1, as in lockstep; if it has not come,
  // the newest older one (counted), and none once it is older than dds.liveness_timeout_s
  // (lockstep::EstimateBook::for_state_realtime).
  const Vec12* realtime_estimate(std::uint64_t k) {
    if (!uses_estimate_ || k == 0) return nullptr;
    drain_estimates();
    const auto pick = estimates_book_.for_state_realtime(k, estimate_max_age_);
    const Vec12* e = pick.tau_c;
    if (pick.late) ++estimates_late_;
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
    return e;
  }

  // Takes the states received; true if one newer than the last answered is among them.
  bool take_new_state(uvms::State& newest) {
    bool any = false;
    while (states_->take_next(scratch_)) {
      if (scratch_.vehicle() != s_.vehicle || scratch_.seq() >= last_step_) continue;
      if (answered_any_ && scratch_.seq() <= answered_) continue;
      newest = scratch_;
      any = true;
    }
    return any;
  }

  // Realtime: a fixed-rate loop at realtime.controller_phase_us of the run's grid
  // (node/rate_loop.hpp). Each tick answers the newest state, waiting for it up to
  // realtime.input_wait_us after the tick; a tick without a new state by then is a late
  // input (counted between the first and the last state answered): that state is answered
  // at the next tick, and its command is late at the plant.
  void realtime() {
    un::RateLoop loop(un::loop_options(s_, s_.realtime.controller_phase_us));
    uvms::State newest;
    std::uint64_t answers = 0, idle_since_answer = 0;
    loop.start(Clock::now());
    while (!rt_.stop_requested()) {
      loop.sleep_to_tick();
      const bool fresh = loop.take_input(
          [&] { return take_new_state(newest); },
          [&](auto timeout) { return states_->wait(timeout) != ud::WaitResult::kShutdown; });
      if (fresh) {
        if (answered_any_ && newest.seq() > answered_ + 1 && controller_) {
          // The states the loop did not answer: the reference passes through them.
          for (std::uint64_t j = answered_ + 1; j < newest.seq(); ++j) controller_->skip(j);
          states_skipped_ += newest.seq() - answered_ - 1;
        }
        answer(newest, realtime_estimate(newest.seq()));
        answered_ = newest.seq();
        answered_any_ = true;
        ++answers;
        late_inputs_ += idle_since_answer;  // ticks between two answers that had no state
        idle_since_answer = 0;
      } else if (answers > 0) {
        ++idle_since_answer;  // counted once a later state shows the run went on
      }
      loop.end_period(Clock::now());
      rt_.health().deadline_misses = loop.stats().overruns;
    }
    loop_stats_ = loop.stats();
  }

  void write_metrics() {
    rt_.metrics()["published"] = {{"uvms/command", commands_.written()},
                                  {"uvms/reference", references_.written()}};
    auto& sum = rt_.metrics()["summary"];
    sum["law"] = std::string(uvms::config::enum_name(s_.controller.law));
    sum["degraded_steps"] = degraded_steps_;
    sum["deadline_misses"] = loop_stats_.overruns;
    if (s_.clock == uvms::config::Clock::kRealtime) {
      sum["controller_deadline_misses"] = loop_stats_.overruns;
      auto& l = rt_.metrics()["controller"]["loop"];
      l = un::loop_metrics(loop_stats_);
      l["late_inputs"] = late_inputs_;
      l["states_skipped"] = states_skipped_;
      l["estimates_late"] = estimates_late_;
      // DEADLINE (node::stream_deadline), when set: periods without a state or an estimate,
      // or our command.
      if (un::stream_deadline(s_).deadline.count() > 0) {
        l["dds_deadline_missed"] = {
            {"requested",
             {{"uvms/state", states_->deadline_missed()},
              {"uvms/estimate", estimates_ ? estimates_->deadline_missed() : 0}}},
            {"offered", {{"uvms/command", commands_.deadline_missed()}}}};
      }
    }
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
      m["estimates_rejected"] = estimates_book_.rejected();
      m["gains_late_periods"] = gains_.late_periods();
      m["gains_slow_periods"] = gains_.slow_periods();
      m["invalid_steps"] = c.invalid_steps;
      m["static_torque_margin_min"] = controller_->generator().stats().min_static_torque_margin;
      m["static_torque_margin_joint"] = controller_->generator().stats().min_margin_joint + 1;
      m["reference_max_clik_error_m"] = controller_->generator().stats().max_ee_error;
    } else {
      sum["deterministic"] = false;
    }
  }

  un::NodeRuntime& rt_;
  const uvms::config::Scenario& s_;
  uvms::model::ModelParams truth_;
  uvms::model::Model nominal_;
  double dt_;
  bool uses_estimate_;
  std::uint64_t last_step_;
  int instances_;
  std::uint64_t estimate_max_age_;  // realtime: the oldest estimate used, in states
  uvms::node::GainsFollower gains_;
  bool optimizer_lost_ = false;  // as last shown in health
  std::optional<ud::Reader<uvms::Estimate>> estimates_;
  ud::Writer<uvms::Command> commands_;
  ud::Writer<uvms::Reference> references_;
  std::optional<uvms::control::Controller> controller_;
  uvms::lockstep::EstimateBook estimates_book_;
  uvms::Command cmd_;
  uvms::Reference ref_;
  bool estimate_lost_ = false;
  bool estimate_stale_ = false;  // lockstep: this answer uses an older estimate than k-1
  std::uint64_t degraded_steps_ = 0;
  // Realtime: the loop's figures.
  un::RateLoopStats loop_stats_{};
  uvms::State scratch_;
  std::uint64_t answered_ = 0;
  bool answered_any_ = false;
  std::uint64_t late_inputs_ = 0, states_skipped_ = 0, estimates_late_ = 0;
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
  return un::run_node(argc, argv,
                      {.name = "controller",
                       .about = "uvms-controller: control laws (uvms/state + uvms/estimate -> "
                                "uvms/command, uvms/reference)"},
                      [](un::NodeRuntime& rt) { return ControllerNode(rt).run(); });
}

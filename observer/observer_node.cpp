// uvms-observer: the NDO as a DDS node (DESIGN.md sections 3 and 5).
//
//   reads  uvms/state (every sample, in order), uvms/gains (observer bandwidth)
//   writes uvms/estimate (state_seq = the state it was computed from), uvms/health
//
// State k -> estimate k: the observer starts from state 0 (estimate 0 = 0) and steps to each
// later state with the torque applied over the step that ended there, exactly as the
// in-process harness does (lockstep::ObserverStep), so a lockstep run over DDS and the harness
// agree bit for bit. No state within dds.liveness_timeout_s: health degraded, keep waiting.
// Lockstep: event-driven, each state as it comes. Realtime: a fixed-rate loop at
// realtime.observer_phase_us after the plant's tick (node/rate_loop.hpp).
// Bandwidths from the optimiser switch in as the controller's gains do (lockstep/
// gains.hpp, node/gains_follower.hpp: lockstep at state n P + D, waiting for the
// period's messages while the optimisers are alive; realtime the newest), bumplessly, before
// the step to that state. (The NDO step runs in this thread,
// not in a DDS callback: waiting for gains inside the receive thread would block the
// reception of those very gains.)
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>

#include "lockstep/gains.hpp"
#include "lockstep/protocol.hpp"
#include "controller/laws.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "node/gains_follower.hpp"
#include "node/node.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "observer/estimator.hpp"
#include "plant/plant.hpp"

using namespace std::chrono_literals;
namespace ud = uvms::dds;
namespace un = uvms::node;
using uvms::dds::seconds;
using uvms::dds::vec12;
using uvms::model::Vec12;
using Clock = std::chrono::steady_clock;

namespace {

int run(un::NodeRuntime& rt) {
  const auto& s = rt.scenario();
  const uvms::model::ModelParams truth = uvms::model::load_model_params(s);
  const uvms::model::Model nominal(uvms::model::nominal_params(truth, s));
  const double dt = static_cast<double>(uvms::plant::plant_options(s.plant).dt_ns) * 1e-9;

  ud::Writer<uvms::Estimate> estimates(rt.participant(), ud::topics::kEstimate, {},
                                       un::stream_deadline(s));
  // (Every vehicle's plant, controller and the whole optimiser pool read every estimate.)
  const std::size_t estimate_readers =
      std::max<std::size_t>(1, uvms::config::processes_in_graph(s, "uvms-plant")) +
      uvms::config::recorders_in_graph(s) +
      (uvms::control::law_traits(s.controller.law).uses_estimate
           ? uvms::config::processes_in_graph(s, "uvms-controller")
           : 0) +
      static_cast<std::size_t>(uvms::lockstep::optimizer_readers(s));
  // Realtime polls a reader; lockstep answers in a callback reader (below).
  std::optional<ud::Reader<uvms::State>> states;
  if (s.clock == uvms::config::Clock::kRealtime) {
    states.emplace(rt.participant(), ud::topics::kState, ud::topics::kState.reader_all_profile,
                   un::stream_deadline(s), rt.intake().gate(ud::topics::kState));
  }
  uvms::node::GainsFollower gains(s, rt.participant(), rt.intake().gate(ud::topics::kGains),
                                  rt.intake().gate(ud::topics::kHealth));
  std::uint64_t switches = 0, bad_bandwidths = 0;
  // The bandwidths that switch in before the step to state k (nullopt: none). In lockstep the
  // caller has waited (unlocked) until the period's gains are complete or given up on.
  const auto select_gains = [&](std::uint64_t k,
                                Clock::time_point since) -> std::optional<uvms::control::GainSet> {
    if (gains.instances() == 0) return std::nullopt;
    if (s.clock == uvms::config::Clock::kRealtime) return gains.take_newest();
    const auto n = gains.switching_at(k);
    if (!n) return std::nullopt;
    gains.drain();
    return gains.finish(*n, since, Clock::now());
  };
  rt.health().set_state(uvms::NODE_RUNNING, "waiting for uvms/state");

  uvms::lockstep::ObserverStep obs(nominal, s, dt);
  uvms::State taken;
  uvms::Estimate out;
  out.vehicle(s.vehicle);
  std::uint64_t steps = 0, rejected = 0, gaps = 0, last_seq = 0, condition_failures = 0;
  double min_margin22 = 1e300, max_discrete = 0;
  constexpr std::uint64_t kCheckEvery = 100;  // the conditions at 10 Hz of simulated time
  bool degraded = false;
  // State k -> estimate k, in order (lockstep::ObserverStep, as the harness).
  auto last_state_at = Clock::now();
  const auto process = [&](const uvms::State& st, Clock::time_point gains_since) {
    last_state_at = gains_since;
    const Vec12 q = vec12(st.q()), dq = vec12(st.dq());
    gains.on_step(st.seq());
    std::optional<uvms::control::GainSet> g;
    if (obs.started()) {
      g = select_gains(st.seq(), gains_since);
      if (st.seq() != last_seq + 1) gaps += st.seq() - last_seq - 1;
    }
    const auto r = obs.on_state(q, dq, vec12(st.tau_commanded()), g ? &*g : nullptr);
    if (r.started) {
      // Estimate 0 must reach every reader of the graph: wait until our writer sees the
      // plant's, the recorders', the controllers' (when the law takes the estimate) and the
      // optimiser instances' (the controller and the optimisers wait for us).
      estimates.wait_for_readers(estimate_readers, seconds(s.dds.discovery_timeout_s));
    }
    switches += r.switched ? 1 : 0;
    bad_bandwidths += r.switch_refused ? 1 : 0;
    if (r.status != uvms::observer::NdoStatus::kOk) {
      ++rejected;
      rt.health().rejected_samples = rejected;
    }
    auto* est = &obs.estimator();
    last_seq = st.seq();
    if (st.seq() % kCheckEvery == 0) {
      const auto c = est->check(q, dq);
      min_margin22 = std::min(min_margin22, c.margin22);
      max_discrete = std::max(max_discrete, c.discrete);
      condition_failures += c.ok() ? 0 : 1;
    }
    if (degraded) {
      degraded = false;
      rt.health().set_state(uvms::NODE_RUNNING);
    }
    out.seq(st.seq());
    out.state_seq(st.seq());
    out.t_ns(st.t_ns());
    for (int i = 0; i < 12; ++i) out.tau_c()[static_cast<std::size_t>(i)] = est->estimate()(i);
    estimates.write(out);
    ++steps;
    rt.health().set_progress(st.t_ns(), st.seq());
  };
  // Takes every state received, in order; the number of this vehicle's.
  const auto take_states = [&] {
    std::size_t n = 0;
    while (states->take_next(taken)) {
      if (taken.vehicle() != s.vehicle) continue;
      process(taken, Clock::now());
      ++n;
    }
    return n;
  };
  uvms::node::RateLoopStats loop_stats{};
  if (s.clock == uvms::config::Clock::kLockstep) {
    // State k is answered on the DDS receive thread (a callback reader: no thread hand-off per
    // step) unless answering would wait, for the first estimate's readers or for the gains
    // switching at k: those states, and every state after them, go to this thread in order,
    // which waits without the lock so that the receive thread can take the gains meanwhile.
    std::mutex mu;
    std::condition_variable queue_cv;
    std::deque<uvms::State> queue;
    bool closed = false;
    // Under mu: true if state k can be answered without waiting.
    const auto ready = [&](std::uint64_t k) {
      if (!obs.started()) return false;
      const auto n = gains.switching_at(k);
      if (!n || gains.lost()) return true;
      gains.drain();
      return gains.complete(*n);
    };
    std::optional<ud::Reader<uvms::State>> callback;
    {
      std::lock_guard lk(mu);
      callback.emplace(rt.participant(), ud::topics::kState,
                       std::function<void(const uvms::State&)>([&](const uvms::State& st) {
                         std::lock_guard lk2(mu);
                         if (closed || st.vehicle() != s.vehicle) return;
                         if (queue.empty() && ready(st.seq())) {
                           process(st, Clock::now());
                           return;
                         }
                         queue.push_back(st);
                         queue_cv.notify_one();
                       }),
                       ud::topics::kState.reader_all_profile, ud::EndpointOptions{},
                       rt.intake().gate(ud::topics::kState));
    }
    const auto liveness = seconds(s.dds.liveness_timeout_s);
    std::unique_lock lk(mu);
    while (!rt.stop_requested()) {
      if (!queue_cv.wait_for(lk, std::min<std::chrono::nanoseconds>(liveness, 100ms),
                             [&] { return !queue.empty() || rt.stop_requested(); })) {
        // Nothing queued; the callback answers. Degraded when no state at all arrives.
        if (!degraded && obs.started() && Clock::now() - last_state_at > liveness) {
          degraded = true;
          rt.health().set_state(uvms::NODE_DEGRADED, "no uvms/state within the liveness timeout");
        }
        continue;
      }
      if (rt.stop_requested()) break;
      const uvms::State st = queue.front();
      const auto since = Clock::now();
      if (obs.started()) {
        if (const auto n = gains.switching_at(st.seq())) {
          gains.wait_for_period(
              *n, since, [&] { return rt.stop_requested(); },
              [&] {
                lk.unlock();
                gains.reader().wait(100ms);
                lk.lock();
              });
        }
      }
      queue.pop_front();
      process(st, since);
    }
    closed = true;
    lk.unlock();
    callback.reset();
  } else {
    // Realtime: a fixed-rate loop at realtime.observer_phase_us of the run's grid
    // (node/rate_loop.hpp); each tick steps through the states received, waiting for the
    // period's up to realtime.input_wait_us after the tick.
    uvms::node::RateLoop loop(uvms::node::loop_options(s, s.realtime.observer_phase_us));
    auto last_state = std::chrono::steady_clock::now();
    loop.start(std::chrono::steady_clock::now());
    while (!rt.stop_requested()) {
      loop.sleep_to_tick();
      const bool fresh = loop.take_input(
          [&] { return take_states() > 0; },
          [&](auto timeout) { return states->wait(timeout) != ud::WaitResult::kShutdown; });
      const auto now = std::chrono::steady_clock::now();
      if (fresh) {
        last_state = now;
      } else if (!degraded && obs.started() && now - last_state > seconds(s.dds.liveness_timeout_s)) {
        degraded = true;
        rt.health().set_state(uvms::NODE_DEGRADED, "no uvms/state within the liveness timeout");
      }
      loop.end_period(std::chrono::steady_clock::now());
      rt.health().deadline_misses = loop.stats().overruns;
    }
    loop_stats = loop.stats();
  }
  auto& m = rt.metrics();
  m["published"] = {{"uvms/estimate", estimates.written()}};
  m["observer"]["steps"] = steps;
  m["observer"]["rejected_states"] = rejected;
  m["observer"]["state_gaps"] = gaps;
  m["observer"]["condition22_margin_min"] = steps ? min_margin22 : 0.0;
  m["observer"]["discrete_dt_lambda_max"] = max_discrete;
  m["observer"]["condition_failures"] = condition_failures;
  m["observer"]["bandwidth_switches"] = switches;
  m["observer"]["gains_late_periods"] = gains.late_periods();
  m["observer"]["gains_slow_periods"] = gains.slow_periods();
  m["observer"]["gains_rejected"] = bad_bandwidths;
  if (s.clock == uvms::config::Clock::kRealtime) {
    m["observer"]["loop"] = uvms::node::loop_metrics(loop_stats);
    // DEADLINE (node::stream_deadline), when set: periods without a state, and without our
    // estimate.
    if (un::stream_deadline(s).deadline.count() > 0) {
      m["observer"]["loop"]["dds_deadline_missed"] = {
          {"requested", {{"uvms/state", states->deadline_missed()}}},
          {"offered", {{"uvms/estimate", estimates.deadline_missed()}}}};
    }
  }
  if (obs.started()) {
    const auto& l = obs.estimator().bandwidth_limit();
    m["observer"]["bandwidth"] = std::vector<double>(l.lambda.data(), l.lambda.data() + 12);
    m["observer"]["bandwidth_feasible"] = l.feasible;
  }
  estimates.wait_for_acknowledgments(seconds(s.dds.liveness_timeout_s));  // as the plant
  rt.results_ready(0);  // before the endpoints are deleted
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return un::run_node(argc, argv,
                      {.name = "observer",
                       .about = "uvms-observer: nonlinear disturbance observer (uvms/state -> "
                                "uvms/estimate)"},
                      run);
}

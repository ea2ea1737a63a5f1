// uvms-plant: the physics process (DESIGN.md sections 2, 3). Publishes uvms/state every step,
// applies uvms/command, publishes uvms/truth, and measures the loop (latency, NDO error).
//
// Start: health RUNNING, then wait (dds.discovery_timeout_s) for a uvms/command writer and
// the graph's uvms/state readers (config::state_readers_in_graph, plus the optimiser
// instances), then state 0.
// lockstep: state k, then wait for the command with state_seq == k (older ones are dropped),
//   apply, step, state k+1, then truth k (off the controller's path); normally on the DDS
//   receive thread as the command arrives (on_command). No command within
//   dds.liveness_timeout_s (wall clock; state 0 also gets dds.discovery_timeout_s): degraded, the
//   safe command for that step, and from then on a wait of one period per step until commands
//   resume. Acknowledgements every 500 steps.
// realtime: a fixed-rate loop at phase 0 of the run's grid (node/rate_loop.hpp). State k is
//   published at tick k; at tick k + 1 the loop takes the commands received meanwhile and
//   steps with the newest one (normally the answer to state k, so an on-time loop reproduces
//   lockstep); none yet, or older than plant.command_timeout_periods periods: the safe command
//   (flags safe | stale). Late command: command k not received by tick k + 1 (its DDS
//   reception time). Deadline miss: state k + 1 published more than a period after its tick.
//   Late wake-ups (more than a period after a tick) are counted apart, as cyclictest would.
// Both: the step protocol's rules (lockstep/protocol.hpp), as the in-process harness: the
//   command that answers the state (lockstep) or the newest (realtime), and the safe command for
//   a command flagged kCommandInvalid (counted in invalid_commands, flag kStateSafeCommand).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>

#include "lockstep/gains.hpp"
#include "lockstep/protocol.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "node/node.hpp"
#include "node/peer_liveness.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "plant/plant.hpp"
#include "plant/run_stats.hpp"

namespace ud = uvms::dds;
namespace un = uvms::node;
using uvms::dds::seconds;
namespace um = uvms::model;
namespace up = uvms::plant;
namespace uc = uvms::config;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::uint64_t kAckEvery = 500;    // steps between acknowledgement waits
constexpr std::size_t kPublishRing = 4096;  // publish wall times by state seq

um::Vec12 to_vec(const uvms::DofVec& a) {
  um::Vec12 v;
  for (int i = 0; i < 12; ++i) v(i) = a[static_cast<std::size_t>(i)];
  return v;
}

template <class A, class V>
void put(A& dst, const V& src) {
  for (int i = 0; i < static_cast<int>(src.size()); ++i) dst[static_cast<std::size_t>(i)] = src(i);
}

void fill_state(const up::StateSample& s, std::uint32_t vehicle, std::uint32_t flags,
                uvms::State& m) {
  m.vehicle(vehicle);
  m.seq(s.k);
  m.state_seq(s.k);
  m.t_ns(s.t_ns);
  put(m.q(), s.q);
  put(m.dq(), s.dq);
  put(m.ddq(), s.ddq);
  put(m.nu(), s.zeta.head<6>());
  m.quat() = {s.quat.x(), s.quat.y(), s.quat.z(), s.quat.w()};
  put(m.tau_applied(), s.tau_applied);
  put(m.tau_commanded(), s.tau_commanded);
  m.ee_pose() = {s.ee_position.x(), s.ee_position.y(), s.ee_position.z(), s.ee_quat.x(),
                 s.ee_quat.y(),     s.ee_quat.z(),     s.ee_quat.w()};
  m.energy(s.energy);
  m.flags(flags);
}

void fill_truth(const up::TruthSample& t, const up::StateSample& s, std::uint32_t vehicle,
                uvms::Truth& m) {
  put(m.q(), s.q);
  put(m.dq(), s.dq);
  m.vehicle(vehicle);
  m.seq(t.k);
  m.state_seq(t.k);
  m.t_ns(t.t_ns);
  put(m.tau_ext(), t.tau_ext);
  put(m.tau_lumped(), t.tau_lumped);
  put(m.current(), t.current);
}

nlohmann::json to_json(const um::Vec12& v) {
  nlohmann::json j = nlohmann::json::array();
  for (int i = 0; i < 12; ++i) j.push_back(v(i));
  return j;
}

// The models and the plant, or a one-line configuration error.
struct Setup {
  std::unique_ptr<um::Model> truth;
  std::unique_ptr<um::Model> nominal;
  std::unique_ptr<up::Plant> plant;
};

Setup make_setup(const uc::Scenario& s) {
  Setup x;
  const um::ModelParams truth_params = um::load_model_params(s);
  x.truth = std::make_unique<um::Model>(truth_params);
  x.nominal = std::make_unique<um::Model>(um::nominal_params(truth_params, s));
  const up::PlantOptions options = up::plant_options(s);
  x.plant = std::make_unique<up::Plant>(*x.truth, *x.nominal, options,
                                        up::Disturbance(s.disturbance, uvms::config::vehicle_seed(s), options.dt_ns),
                                        up::initial_state(uvms::config::initial_of(s)));
  return x;
}

class PlantNode {
 public:
  PlantNode(un::NodeRuntime& rt, up::Plant& plant)
      : rt_(rt),
        s_(rt.scenario()),
        plant_(plant),
        vehicle_(s_.vehicle),
        state_w_(rt.participant(), ud::topics::kState, {}, un::stream_deadline(s_)),
        truth_w_(rt.participant(), ud::topics::kTruth),
        // Every estimate, for the estimate-error metric (a keep-last reader lost some to its
        // depth when the plant polled late: a timing-dependent figure, and more so in a fleet,
        // where every plant receives every vehicle's).
        estimate_r_(rt.participant(), ud::topics::kEstimate,
                    ud::topics::kEstimate.reader_all_profile, {},
                    rt.intake().gate(ud::topics::kEstimate)),
        publish_wall_(kPublishRing),
        publish_seq_(kPublishRing, ~0ULL),
        last_step_(uvms::lockstep::run_steps(s_)),
        liveness_(seconds(s_.dds.liveness_timeout_s)),
        period_(std::chrono::nanoseconds(plant.options().dt_ns)),
        lockstep_(s_.clock == uc::Clock::kLockstep) {
    // Lockstep only: whether a late controller is slow or gone (realtime never waits for it).
    if (lockstep_) controllers_.emplace(rt.participant(), s_, un::nodes_running(s_, "uvms-controller"),
                                       rt.intake().gate(ud::topics::kHealth));
    if (lockstep_) {
      command_r_.emplace(rt.participant(), ud::topics::kCommand,
                         std::function<void(const uvms::Command&)>(
                             [this](const uvms::Command& c) { on_command(c); }),
                         std::string_view{}, ud::EndpointOptions{},
                         rt.intake().gate(ud::topics::kCommand));
    } else {
      command_r_.emplace(rt.participant(), ud::topics::kCommand, std::string_view{},
                         un::stream_deadline(s_), rt.intake().gate(ud::topics::kCommand));
    }
  }

  // Runs the loop; the figures are written (results_ready) before the endpoints are deleted.
  int run() {
    const int rc = loop();
    rt_.results_ready(rc);
    return rc;
  }

 private:
  int loop() {
    const bool lockstep = lockstep_;
    rt_.health().set_progress(0, 0);
    rt_.health().set_state(uvms::NODE_RUNNING, lockstep ? "lockstep: waiting for the controller"
                                                        : "realtime: waiting for the controller");
    wait_for_peers();
    if (rt_.stop_requested()) return finish(lockstep);
    wall_start_ = Clock::now();
    if (lockstep) {
      run_lockstep();
    } else {
      run_realtime();
    }
    wall_end_ = Clock::now();
    // Let every reliable reader (recorder) receive the tail before the writers go away.
    state_w_.wait_for_acknowledgments(liveness_);
    truth_w_.wait_for_acknowledgments(liveness_);
    drain_estimates();
    return finish(lockstep);
  }

  void wait_for_peers() {
    const auto deadline = Clock::now() + seconds(s_.dds.discovery_timeout_s);
    auto left = [&] { return std::max(Clock::duration::zero(), deadline - Clock::now()); };
    if (command_r_->wait_for_writers(1, left()) != ud::WaitResult::kReady) {
      peers_missing_ = true;
    }
    // The optimiser instances (when the law takes their gains) read every state too, and
    // period 0 is solved on state 0.
    const auto readers = uvms::config::state_readers_in_graph(s_) +
                         static_cast<std::size_t>(uvms::lockstep::optimizer_readers(s_));
    if (readers > 0 && state_w_.wait_for_readers(readers, left()) != ud::WaitResult::kReady) {
      peers_missing_ = true;
    }
    // uvms/truth is read by the recorder only: it must hear truth 0 (VOLATILE stream).
    if (const auto rec = uvms::config::recorders_in_graph(s_); rec > 0) {
      truth_w_.wait_for_readers(rec, left());
    }
  }

  // --- publishing -------------------------------------------------------------------------

  void publish_state(std::uint32_t flags) {
    stamp_state(flags);
    send_state();
  }

  // State k into state_msg_, its publish time stamped.
  void stamp_state(std::uint32_t flags) {
    const up::StateSample& s = plant_.measured();  // the sensors' reading (sensors: on)
    fill_state(s, vehicle_, flags, state_msg_);
    const auto slot = static_cast<std::size_t>(s.k % kPublishRing);
    publish_seq_[slot] = s.k;
    publish_wall_[slot] = wall_ns(Clock::now());
  }

  // The controller is alive (its health heartbeats, node/peer_liveness.hpp), the same
  // process as when the last state was published. Main thread, under mu_.
  bool controller_alive_since_publish() {
    controllers_->poll(Clock::now());
    return controllers_->all_alive() && controllers_->changes() == changes_at_publish_;
  }

  // Writes state_msg_ (state k). Lockstep may run far ahead of real time: never more than the
  // writers' KEEP_LAST 1000 history ahead of a slow reliable reader, so every kAckEvery states
  // it waits for the readers' acknowledgements. (Realtime never blocks here.)
  void send_state() {
    const std::uint64_t k = state_msg_.seq();
    if (controllers_) changes_at_publish_ = controllers_->changes();
    state_w_.write(state_msg_);
    rt_.health().set_progress(state_msg_.t_ns(), k);
    if (needs_ack_wait(k)) {
      if (!state_w_.wait_for_acknowledgments(liveness_)) ++ack_timeouts_;
      if (!truth_w_.wait_for_acknowledgments(liveness_)) ++ack_timeouts_;
    }
  }

  bool needs_ack_wait(std::uint64_t k) const { return lockstep_ && k > 0 && k % kAckEvery == 0; }

  void publish_truth() {
    take_truth();
    truth_w_.write(truth_msg_);
  }

  // Truth k into truth_msg_ (valid after apply, until step() moves the plant to k+1).
  void take_truth() {
    const up::TruthSample& t = plant_.truth();
    fill_truth(t, plant_.state(), vehicle_, truth_msg_);
    errors_.add_truth(t.k, t.tau_lumped);
  }

  // --- inputs -----------------------------------------------------------------------------

  void poll_estimates() {
    estimate_r_.take_all([&](const uvms::Estimate& e) {
      if (e.vehicle() != vehicle_) return;
      errors_.add_estimate(e.state_seq(), to_vec(e.tau_c()));
    });
  }

  // The estimates still on their way at the end. In lockstep the observer answers every state:
  // until each state has its estimate (a loaded machine, a fleet, delays the last ones past a
  // 20 ms gap), for at most the liveness timeout; realtime, until a 20 ms gap (100 ms at most).
  void drain_estimates() {
    if (errors_.estimates() == 0) return;
    const auto deadline = Clock::now() + (lockstep_ ? liveness_ : std::chrono::milliseconds(100));
    while (Clock::now() < deadline && !rt_.stop_requested()) {
      poll_estimates();
      if (lockstep_ && errors_.estimates() >= state_w_.written()) break;
      const auto r = estimate_r_.wait(std::chrono::milliseconds(20));
      if (r == ud::WaitResult::kShutdown || (!lockstep_ && r != ud::WaitResult::kReady)) break;
    }
    poll_estimates();
  }

  // Latency of the command answering state seq, once per seq: from the publication of the
  // state to the reception of the command (wall-clock ns, as DDS stamps receptions).
  void record_latency(std::uint64_t seq, std::int64_t received_wall_ns) {
    const auto slot = static_cast<std::size_t>(seq % kPublishRing);
    if (publish_seq_[slot] != seq) return;
    publish_seq_[slot] = ~0ULL;
    latency_.record(received_wall_ns - publish_wall_[slot]);
  }

  void set_degraded(bool degraded, const char* text) {
    if (degraded == degraded_) return;
    degraded_ = degraded;
    rt_.health().set_state(degraded ? uvms::NODE_DEGRADED : uvms::NODE_RUNNING, text);
  }

  // Applies command k (lockstep::apply_command: a command the law could not compute gets the
  // safe command); counts what the plant counted. Returns the state flags it causes.
  std::uint32_t apply_command(const uvms::Command& c) {
    const bool valid = (c.flags() & uvms::kCommandInvalid) == 0;
    switch (uvms::lockstep::apply_command(plant_, to_vec(c.tau()), valid)) {
      case uvms::lockstep::Applied::kRejected:
        ++rt_.health().rejected_samples;
        return 0;
      case uvms::lockstep::Applied::kSafe:
        ++invalid_commands_;
        return uvms::kStateSafeCommand;
      case uvms::lockstep::Applied::kCommand:
        break;
    }
    return 0;
  }

  // --- lockstep ---------------------------------------------------------------------------

  // Lockstep, fast path: command k steps the plant on the DDS receive thread as it arrives
  // (apply, step, state k+1, truth k), which saves a thread hand-off per step
  // (bench/README.md). The main thread takes the steps that may block or wait: state 0, a
  // degraded plant (safe command after dds.liveness_timeout_s, then one period per step), the
  // acknowledgement waits every kAckEvery states, the last state, and stop. It never holds
  // mu_ while it writes or waits on DDS. Lock order: the command reader's Fast DDS lock (the
  // callback runs under it), mu_, then the writers and the estimate reader.
  void on_command(const uvms::Command& c) {
    std::lock_guard lk(mu_);
    if (closed_) return;
    if (c.vehicle() != vehicle_) {
      ++other_vehicle_;
      return;
    }
    ++commands_received_;
    const std::uint64_t seq = c.state_seq();
    record_latency(seq, wall_ns(Clock::now()));
    poll_estimates();
    switch (uvms::lockstep::match_command(seq, expect_)) {
      case uvms::lockstep::CommandMatch::kStale:
        ++stale_commands_;
        ++rt_.health().stale_inputs;
        return;
      case uvms::lockstep::CommandMatch::kFuture:
        ++future_commands_;
        return;
      case uvms::lockstep::CommandMatch::kAnswer:
        break;
    }
    if (main_turn_ || have_stash_ || degraded_ || rt_.stop_requested() ||
        plant_.k() + 1 >= last_step_ || needs_ack_wait(seq + 1)) {
      stash_ = c;
      have_stash_ = true;
      cv_.notify_one();
      return;
    }
    const std::uint32_t flags = apply_command(c);
    take_truth();
    plant_.step();
    expect_ = plant_.k();
    stamp_state(flags);
    send_state();  // no acknowledgement wait: needs_ack_wait(seq + 1) is false
    truth_w_.write(truth_msg_);
    last_publish_ = Clock::now();
  }

  void run_lockstep() {
    // The controller may take a while to answer state 0 (unless it never showed up at all).
    const auto startup =
        peers_missing_ ? liveness_ : std::max(liveness_, seconds(s_.dds.discovery_timeout_s));
    rt_.health().set_state(uvms::NODE_RUNNING, "lockstep");
    std::unique_lock lk(mu_);
    std::uint32_t flags = 0;
    bool truth_pending = false;
    expect_ = plant_.k();
    for (;;) {
      // The main thread's step: publish state k (unlocked), then hand the turn over.
      stamp_state(flags);
      lk.unlock();
      send_state();
      if (truth_pending) truth_w_.write(truth_msg_);  // truth k-1 after state k
      lk.lock();
      truth_pending = false;
      last_publish_ = Clock::now();
      if (plant_.k() >= last_step_ || rt_.stop_requested()) break;
      main_turn_ = false;
      // Wait for the callback's steps until it hands back: a stashed command, a timeout, stop.
      for (;;) {
        const auto timeout = degraded_
                                 ? std::max<Clock::duration>(period_, std::chrono::milliseconds(1))
                                 : (expect_ == 0 ? startup : liveness_);
        // In slices: stop (Ctrl-C) does not notify cv_; estimates are taken meanwhile (an
        // undrained reader would stall the observer's writer while no command comes).
        const auto slice =
            std::min(last_publish_ + timeout, Clock::now() + std::chrono::milliseconds(50));
        const bool woke =
            cv_.wait_until(lk, slice, [&] { return have_stash_ || rt_.stop_requested(); });
        if (woke) break;
        if (Clock::now() >= last_publish_ + timeout) {
          // Past the timeout, a controller that has been alive since state k was published
          // is slow, not gone (it may be waiting for a slow optimiser): wait on. One that
          // died meanwhile, even if restarted since, never saw state k: degrade.
          if (degraded_ || !controller_alive_since_publish()) break;
          if (!slow_) {
            slow_ = true;
            ++slow_commands_;
          }
        }
        poll_estimates();
      }
      main_turn_ = true;
      slow_ = false;
      poll_estimates();
      if (rt_.stop_requested()) break;
      if (have_stash_) {
        have_stash_ = false;
        set_degraded(false, "lockstep: commands resumed");
        flags = apply_command(stash_);
      } else {
        set_degraded(true, "lockstep: no command within dds.liveness_timeout_s: safe command");
        plant_.apply_safe();
        ++degraded_steps_;
        flags = uvms::kStateSafeCommand | uvms::kStateCommandStale;
      }
      take_truth();
      truth_pending = true;
      plant_.step();
      expect_ = plant_.k();
    }
    closed_ = true;
    lk.unlock();
    if (truth_pending) truth_w_.write(truth_msg_);  // stopped before state k+1
  }

  // --- realtime ---------------------------------------------------------------------------

  void run_realtime() {
    // The grid's phase 0 (node/rate_loop.hpp): state k at tick k, the step of period k at
    // tick k + 1 with the newest command, then state k + 1.
    un::RateLoop loop(un::loop_options(s_, 0));
    uvms::lockstep::RealtimeCommands commands(
        static_cast<std::uint64_t>(s_.plant.command_timeout_periods));
    std::uint32_t flags = 0;
    Clock::time_point last_receipt = Clock::now();
    rt_.health().set_state(uvms::NODE_RUNNING, "realtime");
    loop.start(Clock::now());
    loop.sleep_to_tick();
    publish_state(flags);
    loop.end_period(Clock::now());
    while (!rt_.stop_requested() && plant_.k() < last_step_) {
      const auto late = loop.sleep_to_tick();
      wake_.record(late.count());
      if (rt_.stop_requested()) break;
      const std::uint64_t k = plant_.k();
      // Command k is on time if it was received by this tick (its reception time, not the
      // time this thread looked: a late wake-up is counted above, not here).
      const std::int64_t tick_wall_ns = wall_ns(loop.tick());
      bool fresh = false, on_time = false;
      ud::SampleMeta meta;
      while (command_r_->take_next(command_, meta)) {
        if (command_.vehicle() != vehicle_) {
          ++other_vehicle_;
          continue;
        }
        ++commands_received_;
        record_latency(command_.state_seq(), meta.reception_ns);
        last_receipt = Clock::now();
        if (command_.state_seq() == k && meta.reception_ns <= tick_wall_ns) on_time = true;
        if (commands.offer(command_.state_seq())) {
          newest_ = command_;
          fresh = true;
        } else {
          ++stale_commands_;
          ++rt_.health().stale_inputs;
        }
      }
      if (!on_time) ++late_commands_;
      poll_estimates();
      if (commands.stale_at(k)) {
        plant_.apply_safe();
        flags = uvms::kStateSafeCommand | uvms::kStateCommandStale;
        ++stale_steps_;
      } else {
        // Otherwise the plant holds the last one (its safe command included).
        flags = fresh ? apply_command(newest_) : (flags & uvms::kStateSafeCommand);
      }
      if (!on_time) flags |= uvms::kStateCommandLate;
      const bool silent = Clock::now() - last_receipt > liveness_;
      set_degraded(silent, silent ? "realtime: no command within dds.liveness_timeout_s"
                                  : "realtime: commands resumed");
      if (degraded_) ++degraded_steps_;
      publish_truth();
      plant_.step();
      publish_state(flags);
      loop.end_period(Clock::now());
      rt_.health().deadline_misses = loop.stats().overruns;
    }
    loop_stats_ = loop.stats();
  }

  // A steady_clock time point on the wall clock of DDS timestamps (ns since 1970).
  std::int64_t wall_ns(Clock::time_point t) const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(t - steady0_).count() + wall0_ns_;
  }

  // --- metrics ----------------------------------------------------------------------------

  int finish(bool lockstep) {
    const up::PlantCounters& c = plant_.counters();
    if (wall_end_ == Clock::time_point{}) wall_end_ = Clock::now();
    if (wall_start_ == Clock::time_point{}) wall_start_ = wall_end_;
    const double wall = std::chrono::duration<double>(wall_end_ - wall_start_).count();
    const double sim = static_cast<double>(plant_.t_ns()) * 1e-9;
    nlohmann::json& m = rt_.metrics();
    m["published"] = {{"uvms/state", state_w_.written()}, {"uvms/truth", truth_w_.written()}};
    nlohmann::json& sm = m["summary"];
    sm["steps"] = c.steps;
    sm["sim_duration_s"] = sim;
    sm["wall_s"] = wall;
    sm["real_time_factor"] = wall > 0 ? sim / wall : 0.0;
    sm["degraded_steps"] = degraded_steps_;
    sm["deterministic"] = lockstep && degraded_steps_ == 0 && !rt_.stop_requested();
    sm["tau_max_abs"] = to_json(c.tau_max_abs);
    sm["tau_limit_violations"] = c.tau_limit_violations;
    sm["rejected_commands"] = c.rejected_commands;
    sm["estimate_error_rms"] =
        errors_.matched() > 0 ? to_json(errors_.rms()) : nlohmann::json(nullptr);
    sm["loop_latency_us"] =
        latency_.count() == 0
            ? nlohmann::json(nullptr)
            : nlohmann::json{{"p50", latency_.percentile_ns(0.5) * 1e-3},
                             {"p99", latency_.percentile_ns(0.99) * 1e-3},
                             {"max", static_cast<double>(latency_.max_ns()) * 1e-3}};
    nlohmann::json& p = m["plant"];
    p["clock"] = lockstep ? "lockstep" : "realtime";
    p["safe_steps"] = c.safe_steps;
    p["stale_steps"] = stale_steps_;
    // State k + 1 published more than a period after its tick.
    p["deadline_misses"] = loop_stats_.overruns;
    if (!lockstep) {
      // The realtime loop: command k not received by tick k + 1 is late; waking up more than
      // a period after a tick is what cyclictest's "over 1 ms" counts at 1 kHz.
      sm["late_commands"] = late_commands_;
      sm["late_commands_share"] =
          c.steps > 0 ? static_cast<double>(late_commands_) / static_cast<double>(c.steps) : 0.0;
      sm["plant_deadline_misses"] = loop_stats_.overruns;
      p["loop"] = un::loop_metrics(loop_stats_);
      // DEADLINE (node::stream_deadline), when set: periods without a command, and without our
      // state.
      if (un::stream_deadline(s_).deadline.count() > 0) {
        p["loop"]["dds_deadline_missed"] = {
            {"requested", {{"uvms/command", command_r_->deadline_missed()}}},
            {"offered", {{"uvms/state", state_w_.deadline_missed()}}}};
      }
      p["loop"]["wake_us"] = {{"p50", wake_.percentile_ns(0.5) * 1e-3},
                              {"p99", wake_.percentile_ns(0.99) * 1e-3},
                              {"max", static_cast<double>(wake_.max_ns()) * 1e-3}};
    }
    p["commands_received"] = commands_received_;
    p["stale_commands"] = stale_commands_;
    p["future_commands"] = future_commands_;
    p["invalid_commands"] = invalid_commands_;
    p["other_vehicle_commands"] = other_vehicle_;
    p["commands_lost"] = command_r_->lost();
    p["latency_samples"] = latency_.count();
    p["estimates_received"] = errors_.estimates();
    p["estimates_matched"] = errors_.matched();
    p["channel_violations"] = c.channel_violations;
    p["peers_missing_at_start"] = peers_missing_;
    p["ack_timeouts"] = ack_timeouts_;
    p["slow_commands"] = slow_commands_;
    p["topics"] = {
        {"uvms/state", {{"published", state_w_.written()}, {"failed", state_w_.failed()}}},
        {"uvms/truth", {{"published", truth_w_.written()}, {"failed", truth_w_.failed()}}}};
    return 0;
  }

  un::NodeRuntime& rt_;
  const uc::Scenario& s_;
  up::Plant& plant_;
  std::uint32_t vehicle_;
  ud::Writer<uvms::State> state_w_;
  ud::Writer<uvms::Truth> truth_w_;
  ud::Reader<uvms::Estimate> estimate_r_;
  uvms::State state_msg_{};
  uvms::Truth truth_msg_{};
  uvms::Command command_{};
  uvms::Command newest_{};
  std::vector<std::int64_t> publish_wall_;  // wall-clock ns
  // The wall clock of DDS timestamps against steady_clock, taken once.
  Clock::time_point steady0_ = Clock::now();
  std::int64_t wall0_ns_ = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count();
  up::LatencyHistogram wake_;  // realtime: how late the loop woke after each tick
  un::RateLoopStats loop_stats_{};
  std::uint64_t late_commands_ = 0;
  std::vector<std::uint64_t> publish_seq_;
  up::LatencyHistogram latency_;
  up::EstimateError errors_;
  std::uint64_t last_step_;  // the plant publishes state last_step_ and stops
  Clock::duration liveness_;
  Clock::duration period_;
  Clock::time_point wall_start_{}, wall_end_{};
  Clock::time_point last_publish_{};
  bool lockstep_;
  bool degraded_ = false;
  bool peers_missing_ = false;
  std::uint64_t degraded_steps_ = 0, stale_steps_ = 0;
  std::uint64_t commands_received_ = 0, stale_commands_ = 0, future_commands_ = 0;
  std::uint64_t other_vehicle_ = 0, ack_timeouts_ = 0;
  std::uint64_t invalid_commands_ = 0;  // flagged invalid by the controller: safe command
  std::uint64_t slow_commands_ = 0;  // lockstep: commands that came after the timeout, alive
  std::optional<un::PeerLiveness> controllers_;  // lockstep: the graph's uvms-controllers
  std::uint64_t changes_at_publish_ = 0;
  bool slow_ = false;
  // Lockstep: the receive thread's steps and the main thread's turn (on_command).
  std::mutex mu_;
  std::condition_variable cv_;
  std::uint64_t expect_ = 0;  // the state whose command steps the plant
  bool main_turn_ = true;     // the main thread steps: the callback only stashes
  bool have_stash_ = false;   // command expect_ arrived during the main thread's turn
  uvms::Command stash_{};
  bool closed_ = false;
  // Last: deleted first, so its callback never sees the members above gone.
  std::optional<ud::Reader<uvms::Command>> command_r_;
};

}  // namespace

int main(int argc, char** argv) {
  return un::run_node(
      argc, argv,
      {.name = "plant",
       .about = "uvms-plant: the UVMS physics (RK4, actuator limits, disturbances) over DDS"},
      [](un::NodeRuntime& rt) {
        Setup setup;
        try {
          setup = make_setup(rt.scenario());
        } catch (const std::exception& e) {  // bad model file, parameters or plant section
          std::fprintf(stderr, "uvms-plant: %s\n", e.what());
          rt.metrics()["error"] = e.what();
          return 2;
        }
        PlantNode node(rt, *setup.plant);
        return node.run();
      });
}

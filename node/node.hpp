#pragma once
// The common shell of every UVMS node process: command line, scenario, DDS participant,
// health heartbeat, Ctrl-C/SIGTERM, metrics on exit, and one-line errors.
//
//   int main(int argc, char** argv) {
//     return uvms::node::run_node(argc, argv, {.name = "plant", .about = "..."},
//                                 [](uvms::node::NodeRuntime& rt) { ...; return 0; });
//   }

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "config/node_cli.hpp"
#include "config/scenario.hpp"
#include "node/health.hpp"
#include "node/intake.hpp"
#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "node/rate_loop.hpp"

namespace uvms::node {

using dds::Participant;

struct NodeDescription {
  std::string name;   ///< default node name (health, logs, metrics)
  std::string about;  ///< one line for --help
  /// Adds node-specific command-line options (optional).
  std::function<void(CLI::App&)> add_options = {};
};

/// What a node's body works with. Owned by run_node().
class NodeRuntime {
 public:
  /// role: the node program's (NodeDescription::name), in its DDS identity (node/intake.hpp);
  /// the run id comes from $UVMS_RUN_ID (set by uvms-compose), else none.
  NodeRuntime(const config::NodeArgs& args, config::Scenario scenario, std::string role);
  ~NodeRuntime();

  const config::Scenario& scenario() const { return scenario_; }
  const config::NodeArgs& args() const { return args_; }
  const std::string& name() const { return args_.name; }
  int domain() const { return domain_; }
  Participant& participant() { return *participant_; }
  HealthPublisher& health() { return *health_; }
  /// The gates of this node's readers and their refusal counts (written to metrics "rejected"
  /// on exit, and into health's rejected_samples by the nodes).
  Intake& intake() { return *intake_; }
  /// Written to --metrics on exit. Keys under "summary" are merged by uvms-compose into
  /// the run's summary.json; everything else stays under nodes.NAME.
  nlohmann::json& metrics() { return metrics_; }

  /// True after SIGINT/SIGTERM (or request_stop()).
  bool stop_requested() const { return stop_; }
  /// Wakes every DDS wait of this node and makes stop_requested() true.
  void request_stop();
  /// Sleeps until request_stop() or timeout (wall clock); returns stop_requested().
  bool wait_for_stop(std::chrono::nanoseconds timeout);

  /// The run is over: metrics() holds its figures and the node's files are closed. Writes
  /// --metrics now, before the node's DDS endpoints are deleted, and bounds the rest of the
  /// exit (endpoint and participant teardown) to 2 s: if Fast DDS blocks there, the process
  /// exits with `rc` (stderr says so). Seen after a peer was SIGKILLed: deleting a writer
  /// whose dead reader never acknowledged races the writer's periodic heartbeat, which then
  /// spins for ever holding the writer's mutex (Fast DDS 2.9.1; 4 of 63 kill-a-node runs).
  /// Call once at the end of the body, before its endpoints go out of scope; run_node calls
  /// it after the body otherwise. Later calls do nothing.
  void results_ready(int rc);

 private:
  friend int run_node(int, char**, const NodeDescription&, const std::function<int(NodeRuntime&)>&);
  std::function<void(int)> on_results_;
  bool results_done_ = false;

  config::NodeArgs args_;
  config::Scenario scenario_;
  int domain_ = 0;
  std::atomic<bool> stop_{false};
  std::mutex stop_m_;
  std::condition_variable stop_cv_;
  std::unique_ptr<Participant> participant_;
  std::unique_ptr<HealthPublisher> health_;
  std::unique_ptr<Intake> intake_;
  nlohmann::json metrics_ = nlohmann::json::object();
};

/// Fixes glibc's allocator thresholds for a long-running node (run_node calls it first):
/// blocks of 256 KiB and more, such as the DDS receive buffers, get their own mapping and go
/// back to the system when freed, instead of staying in the heap for good (bench/soak.sh).
void fix_allocator_thresholds();

/// The realtime loop of a node of this scenario: period plant.dt_s, the given phase, the
/// run's epoch (UVMS_EPOCH_NS), realtime.input_wait_us.
RateLoopOptions loop_options(const config::Scenario& s, double phase_us);
/// A loop's figures for a node's metrics ("loop").
nlohmann::json loop_metrics(const RateLoopStats& stats);

/// The DEADLINE of the 1 kHz streams (uvms/state, uvms/command, uvms/estimate) for their
/// writers and the loops' readers: in realtime realtime.deadline_periods x plant.dt_s (0, the
/// default: none), in lockstep none. With a deadline, every writer of these streams must offer
/// it, or the loops' readers, which request it, do not match that writer.
dds::EndpointOptions stream_deadline(const config::Scenario& s);

/// The participant's network from the scenario (config::network_plan: interfaces, peers,
/// discovery server, participant indices). Throws ConfigError.
dds::Network network_options(const config::Scenario& s);

/// Parses the command line, loads the scenario, creates the participant and health, runs
/// body, writes the metrics file and maps failures to a one-line message and exit code:
/// 0 ok, 1 runtime failure, 2 bad command line or configuration, body's code otherwise.
/// A process on SCHED_FIFO or SCHED_RR (uvms-compose's `sched:`) locks its memory first
/// (mlockall), so that no page fault delays its loop; metrics "sched" says what it ran on.
int run_node(int argc, char** argv, const NodeDescription& description,
             const std::function<int(NodeRuntime&)>& body);

}  // namespace uvms::node

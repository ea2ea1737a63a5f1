#pragma once
// The scenario file's sections. To add a section: write the struct with in-class
// defaults (`{}` on members without one) and `operator==`, its Visit(), and a
// Field() line in the parent's Visit().

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config/control_section.hpp"
#include "config/model_section.hpp"
#include "config/optimizer_section.hpp"
#include "config/recorder_section.hpp"
#include "config/plant_section.hpp"
#include "config/schema.hpp"
#include "config/sensor_section.hpp"

namespace uvms::config {

class SectionChecker;

/// Highest DDS domain id (RTPS port arithmetic limit).
inline constexpr int kMaxDomain = 232;
/// Longest process name (fits DDS string bounds in health samples).
inline constexpr std::size_t kMaxProcessNameLength = 31;

enum class Clock { kLockstep, kRealtime };
enum class DdsVendor { kFastdds, kCyclonedds };
/// dds.security: off, or on (DDS Security from dds.security_dir).
enum class Security { kOff, kOn };
/// dds.discovery: unicast peers, or the Fast DDS discovery server (DESIGN.md section 10.6).
enum class DiscoveryMode { kPeers, kServer };
/// A process entry's vendor: the graph's (dds.vendor) unless named.
enum class ProcessVendor { kDefault, kFastdds, kCyclonedds };
enum class RestartPolicy { kNever, kOnFailure };
/// A process's CPU scheduling policy (sched(7)); kAuto picks by role (ProcessConfig).
enum class SchedPolicy { kAuto, kOther, kBatch, kIdle, kFifo, kRr };

template <>
struct EnumTraits<Clock> {
  static constexpr std::array<std::string_view, 2> kNames{"lockstep", "realtime"};
};
template <>
struct EnumTraits<DdsVendor> {
  static constexpr std::array<std::string_view, 2> kNames{"fastdds", "cyclonedds"};
};
template <>
struct EnumTraits<Security> {
  static constexpr std::array<std::string_view, 2> kNames{"off", "on"};
};
template <>
struct EnumTraits<DiscoveryMode> {
  static constexpr std::array<std::string_view, 2> kNames{"peers", "server"};
};
template <>
struct EnumTraits<ProcessVendor> {
  static constexpr std::array<std::string_view, 3> kNames{"default", "fastdds", "cyclonedds"};
};
template <>
struct EnumTraits<RestartPolicy> {
  static constexpr std::array<std::string_view, 2> kNames{"never", "on-failure"};
};
template <>
struct EnumTraits<SchedPolicy> {
  static constexpr std::array<std::string_view, 6> kNames{"auto", "other", "batch",
                                                          "idle", "fifo",  "rr"};
};

/// The real-time priority of `sched: fifo | rr` when `priority` is 0 (auto).
inline constexpr int kDefaultRealtimePriority = 50;
/// The nice value of `sched: batch` picked by `auto` for optimisers.
inline constexpr int kDefaultBatchNice = 10;

/// `dds:` DDS vendor, domain and QoS.
struct DdsConfig {
  // Cyclone: measured faster on this machine, lockstep and realtime (README, DDS vendors).
  DdsVendor vendor = DdsVendor::kCyclonedds;
  int domain = 0;
  std::string profiles_file = "qos/fastdds_profiles.xml";
  std::string cyclone_config_file = "qos/cyclonedds.xml";
  std::string participant_profile = "uvms_participant";
  double liveness_timeout_s = 2.0;
  double discovery_timeout_s = 10.0;
  // DDS Security (DESIGN.md section 10.5): every participant authenticates with its identity in
  // security_dir (uvms-compose security init), data and discovery are encrypted, and each
  // node may write only its own topics.
  Security security = Security::kOff;
  std::string security_dir{};  ///< relative: to the current directory
  // The network (DESIGN.md section 10.6). With hosts:, each process uses its host's address
  // and the peers are every host's address (uvms-compose up --host writes them here).
  std::vector<std::string> interfaces{"127.0.0.1"};  ///< IPv4 addresses or interface names
  std::vector<std::string> peers{};                  ///< IPv4; empty: the interfaces'
  DiscoveryMode discovery = DiscoveryMode::kPeers;
  std::string discovery_server{};  ///< ADDRESS[:PORT]; empty: see Visit

  bool operator==(const DdsConfig&) const = default;
};

template <class Archive>
void Visit(Archive& a, DdsConfig& s) {
  a.Field("vendor", s.vendor,
          {.help = "DDS implementation of the graph; a process entry's vendor overrides it"});
  a.Field("domain", s.domain, {.min = 0, .max = kMaxDomain, .help = "DDS domain id"});
  a.Field("profiles_file", s.profiles_file,
          {.help = "QoS/transport XML; relative paths are relative to the scenario file's folder, "
                   "then the installed data folder"});
  a.Field("cyclone_config_file", s.cyclone_config_file,
          {.help = "Cyclone DDS transport/discovery XML of the cyclonedds participants (endpoint "
                   "QoS comes from profiles_file); $CYCLONEDDS_URI, when set, is applied after it "
                   "and wins; paths resolve as profiles_file, and the default is also looked for "
                   "beside profiles_file"});
  a.Field("participant_profile", s.participant_profile,
          {.help = "participant profile name in profiles_file"});
  a.Field("liveness_timeout_s", s.liveness_timeout_s,
          {.unit = "s",
           .min = 0.05,
           .max = 600,
           .min_exclusive = true,
           .help = "wall-clock time after which a silent peer counts as gone"});
  a.Field("discovery_timeout_s", s.discovery_timeout_s,
          {.unit = "s",
           .min = 0,
           .max = 600,
           .min_exclusive = true,
           .help = "wall-clock time to wait for required peers to appear"});
  a.Field("security", s.security,
          {.help = "DDS Security on: authentication, encryption and per-node permissions from "
                   "security_dir; one vendor for the whole graph"});
  a.Field("security_dir", s.security_dir,
          {.help = "the folder uvms-compose security init made (relative: to the current "
                   "directory)"});
  a.Field("interfaces", s.interfaces,
          {.help = "IPv4 addresses or interface names (lo, eth0) every participant sends and "
                   "listens on; with hosts:, each process uses its host's address instead"});
  a.Field("peers", s.peers,
          {.help = "IPv4 addresses probed for participants (discovery: peers); empty: the "
                   "interfaces' addresses, and with hosts: every host's address"});
  a.Field("discovery", s.discovery,
          {.help = "peers (unicast to dds.peers) or server (the Fast DDS discovery server, "
                   "started by uvms-compose as the process 'discovery'; Fast DDS only)"});
  a.Field("discovery_server", s.discovery_server,
          {.help = "ADDRESS[:PORT] of the discovery server (port 11811 if left out); empty: "
                   "the first interface's address, or with hosts: the recorder's host"});
}

/// Validates the peers' and the discovery server's addresses (interface names: Validate of
/// Scenario, which knows whether hosts: replaces them).
void Validate(SectionChecker& c, const DdsConfig& s);

/// `realtime:` the phase-aligned fixed-rate loops of clock: realtime (DESIGN.md section 10.3).
/// Every loop ticks on one grid of CLOCK_MONOTONIC (origin: uvms-compose's UVMS_EPOCH_NS, else
/// 0) with period plant.dt_s: the plant at phase 0, the observer and the controller at their
/// phases, so that command k normally reaches the plant before its tick k + 1.
struct RealtimeSection {
  double observer_phase_us = 100;
  double controller_phase_us = 100;
  double input_wait_us = 850;
  int deadline_periods = 0;

  bool operator==(const RealtimeSection&) const = default;
};

template <class Archive>
void Visit(Archive& a, RealtimeSection& s) {
  a.Field("observer_phase_us", s.observer_phase_us,
          {.unit = "us", .min = 0, .max = 1e6,
           .help = "the observer's tick after the plant's, within the period"});
  a.Field("controller_phase_us", s.controller_phase_us,
          {.unit = "us", .min = 0, .max = 1e6,
           .help = "the controller's tick after the plant's, within the period"});
  a.Field("input_wait_us", s.input_wait_us,
          {.unit = "us", .min = 0, .max = 1e6,
           .help = "how long after its tick the observer or the controller waits for the "
                   "period's state before it counts it late and answers the newest it has"});
  a.Field("deadline_periods", s.deadline_periods,
          {.unit = "periods", .min = 0, .max = 1000,
           .help = "DDS DEADLINE of uvms/state, uvms/command and uvms/estimate, offered by "
                   "their writers and requested by the loops' readers, in plant periods (0: "
                   "none); misses are counted in each node's loop metrics"});
}

/// One entry of `processes:`; the list order is the start order.
struct ProcessConfig {
  // `{}` on every member keeps designated initializers free of -Wmissing-field-initializers.
  std::string name{};
  std::string command{};
  std::vector<std::string> args{};
  std::vector<int> cpus{};
  bool required = true;
  bool wait_ready = true;
  double ready_timeout_s = 15.0;
  RestartPolicy restart = RestartPolicy::kNever;
  int max_restarts = 3;
  bool ends_run = false;
  double stop_grace_s = 3.0;
  SchedPolicy sched = SchedPolicy::kAuto;
  int priority = 0;
  int nice = 0;
  ProcessVendor vendor = ProcessVendor::kDefault;
  std::string host{};  ///< a name of hosts:; required when hosts: is given

  bool operator==(const ProcessConfig&) const = default;
};

template <class Archive>
void Visit(Archive& a, ProcessConfig& s) {
  a.Field("name", s.name, {.help = "unique node name: 1-31 of a-z 0-9 _ -", .required = true});
  a.Field("command", s.command, {.help = "executable to run", .required = true});
  a.Field("args", s.args, {.help = "command-line arguments"});
  a.Field("cpus", s.cpus, {.min = 0, .help = "CPU ids to pin the process to; empty = no pinning"});
  a.Field("required", s.required, {.help = "the run fails if this process fails"});
  a.Field("wait_ready", s.wait_ready,
          {.help = "wait for the node's health sample with state running before starting the next "
                   "process"});
  a.Field("ready_timeout_s", s.ready_timeout_s,
          {.unit = "s",
           .min = 0,
           .max = 600,
           .min_exclusive = true,
           .help = "how long wait_ready waits"});
  a.Field("restart", s.restart, {.help = "restart policy when the process exits"});
  a.Field("max_restarts", s.max_restarts,
          {.min = 0, .max = 100, .help = "restarts before giving up"});
  a.Field("ends_run", s.ends_run, {.help = "the run ends when this process exits with 0"});
  a.Field("stop_grace_s", s.stop_grace_s,
          {.unit = "s",
           .min = 0,
           .max = 60,
           .min_exclusive = true,
           .help = "SIGINT, then SIGKILL after this"});
  a.Field("sched", s.sched,
          {.help = "CPU scheduling policy, set before exec so that every DDS thread inherits it: "
                   "auto = fifo for uvms-plant, uvms-controller and uvms-observer, idle for "
                   "uvms-optimizer, other for the rest; fifo and rr processes also lock their "
                   "memory (mlockall)"});
  a.Field("priority", s.priority,
          {.min = 0, .max = 99,
           .help = "real-time priority of fifo and rr (1-99); 0 = 50 (measured: priorities "
                   "by role, 60 for the plant and 55 for the controller, did no better)"});
  a.Field("nice", s.nice,
          {.min = -20, .max = 19, .help = "nice value of other and batch processes"});
  a.Field("vendor", s.vendor,
          {.help = "DDS implementation of this process (uvms nodes and tools): default = "
                   "dds.vendor; the vendors interoperate on one domain"});
  a.Field("host", s.host,
          {.help = "the host (a name of hosts:) this process runs on; uvms-compose up --host "
                   "NAME starts that host's processes"});
}

/// One entry of `hosts:` (DESIGN.md section 10.6): a machine of a run split across hosts.
struct HostConfig {
  std::string name{};
  std::string address{};  ///< IPv4: its participants' interface, and a peer of every host

  bool operator==(const HostConfig&) const = default;
};

template <class Archive>
void Visit(Archive& a, HostConfig& s) {
  a.Field("name", s.name, {.help = "host name: 1-31 of a-z 0-9 _ -", .required = true});
  a.Field("address", s.address, {.help = "its IPv4 address", .required = true});
}

/// The policy, priority and nice value a process runs with once `auto` and 0 are resolved.
struct ResolvedSched {
  SchedPolicy policy = SchedPolicy::kOther;
  int priority = 0;  ///< fifo and rr
  int nice = 0;      ///< other and batch
};
ResolvedSched resolve_sched(const ProcessConfig& p);

/// Rejects names that are not [a-z0-9_-]{1,31}.
void Validate(SectionChecker& c, const ProcessConfig& s);

/// The whole scenario file.
struct Scenario {
  std::string name{};
  Clock clock = Clock::kLockstep;
  std::uint64_t seed = 1;
  std::uint32_t vehicle = 0;
  /// A fleet (DESIGN.md section 10.6): vehicles 0..vehicles-1, each with its own plant,
  /// observer and controller (uvms-compose starts them), one optimiser pool for all.
  std::uint32_t vehicles = 1;
  /// Vehicle k starts at initial.position + k fleet_offset_m and its object is at
  /// target.object_position + k fleet_offset_m (NED, m): the same task, side by side.
  std::array<double, 3> fleet_offset_m{0, 4, 0};
  double duration_s = 30.0;
  ModelSection model{};
  UncertaintySection uncertainty{};
  InitialSection initial{};
  DisturbanceSection disturbance{};
  PlantSection plant{};
  SensorsSection sensors{};
  ActuatorsSection actuators{};
  TargetSection target{};
  ReferenceSection reference{};
  ControllerSection controller{};
  GainsSection gains{};
  HinfSection hinf{};
  ObserverSection observer{};
  OptimizerSection optimizer{};
  RecorderSection recorder{};
  RealtimeSection realtime{};
  DdsConfig dds{};
  std::vector<HostConfig> hosts{};
  std::vector<ProcessConfig> processes{};

  /// File the scenario was loaded from (not a YAML key); empty for parsed text.
  std::filesystem::path source_file{};

  bool operator==(const Scenario&) const = default;
};

template <class Archive>
void Visit(Archive& a, Scenario& s) {
  a.Field("name", s.name, {.help = "scenario name"});
  a.Field("clock", s.clock,
          {.help = "lockstep (simulated time, nodes step together) or realtime (wall clock)"});
  a.Field("seed", s.seed, {.help = "base random seed"});
  a.Field("vehicle", s.vehicle,
          {.min = 0, .max = 1000,
           .help = "vehicle id (of a fleet: which vehicle a process serves; uvms-compose sets it)"});
  a.Field("vehicles", s.vehicles,
          {.min = 1, .max = 16,
           .help = "fleet size: uvms-compose starts plant, observer and controller per vehicle "
                   "(ids 0..vehicles-1) and one optimiser pool serving all"});
  a.Field("fleet_offset_m", s.fleet_offset_m,
          {.unit = "m",
           .help = "vehicle k's initial position and object are offset by k times this (NED)"});
  a.Field(
      "duration_s", s.duration_s,
      {.unit = "s", .min = 0, .max = 1e6, .min_exclusive = true, .help = "simulated time to run"});
  a.Field("model", s.model, {.help = "UVMS parameter file"});
  a.Field("uncertainty", s.uncertainty, {.help = "nominal-model error (paper: 15 %)"});
  a.Field("initial", s.initial, {.help = "state at t = 0"});
  a.Field("disturbance", s.disturbance, {.help = "external disturbance and current"});
  a.Field("plant", s.plant, {.help = "integration and actuator limits"});
  a.Field("sensors", s.sensors, {.help = "measured state: noise, bias, rate, delay (DESIGN.md 10.7)"});
  a.Field("actuators", s.actuators, {.help = "thruster and joint-drive dynamics (DESIGN.md 10.7)"});
  a.Field("target", s.target, {.help = "object to reach"});
  a.Field("reference", s.reference, {.help = "end-effector path to joint/vehicle references"});
  a.Field("controller", s.controller, {.help = "control law and loop"});
  a.Field("gains", s.gains, {.help = "default gains and their bounds"});
  a.Field("hinf", s.hinf, {.help = "H-infinity performance-output weights (DESIGN.md 10.1)"});
  a.Field("observer", s.observer, {.help = "nonlinear disturbance observer"});
  a.Field("optimizer", s.optimizer, {.help = "online gains optimiser (DESIGN.md section 7)"});
  a.Field("recorder", s.recorder, {.help = "recording of the run (uvms-recorder)"});
  a.Field("realtime", s.realtime,
          {.help = "phase-aligned fixed-rate loops of clock: realtime (DESIGN.md 10.3)"});
  a.Field("dds", s.dds, {.help = "DDS settings"});
  a.Field("hosts", s.hosts,
          {.help = "machines of a run split across hosts: name and IPv4 address; each process "
                   "then names its host"});
  a.Field("processes", s.processes, {.help = "processes to start, in start order"});
}

/// Cross-field checks: unique process names.
void Validate(SectionChecker& c, const Scenario& s);

/// Finds a data file named relative to the scenario: tries the scenario's folder,
/// its parent (so deploy/scenarios/x.yaml finds deploy/qos/...), then the installed
/// data folder. Absolute paths are returned if they exist. Throws ConfigError
/// `cannot find 'REL' (looked in A, B, C)`.
std::filesystem::path resolve_data_path(const Scenario& scenario, const std::string& relative);
/// dds.cyclone_config_file resolved as resolve_data_path does; the default name, when it is not
/// found there, is also looked for beside the resolved profiles_file. Throws ConfigError.
std::filesystem::path resolve_cyclone_config(const Scenario& scenario);

/// The installed data folder, e.g. /usr/local/share/uvms.
std::filesystem::path installed_data_dir();

/// The network a participant of this scenario uses (DESIGN.md section 10.6): dds.interfaces
/// with names resolved to addresses, the peers (dds.peers, else the interfaces'), the
/// discovery server, and the participant indices every participant probes. Throws ConfigError.
struct NetworkPlan {
  std::vector<std::string> interfaces;  ///< IPv4
  std::vector<std::string> peers;       ///< IPv4
  bool server = false;                  ///< dds.discovery: server
  std::string server_address;
  int server_port = 11811;
  int participants = 32;
};
NetworkPlan network_plan(const Scenario& scenario);

/// The IPv4 address of this host's interface `name`, or `name` itself when it is an IPv4
/// address; nullopt when there is no such interface.
std::optional<std::string> interface_address(const std::string& name);
/// This host's interfaces with an IPv4 address ("lo 127.0.0.1, eth0 10.0.0.2").
std::string interface_list();

/// How many DDS participants a graph has at most: its processes (an optimiser entry counts
/// optimizer.instances), one uvms-compose per host and 8 for tools, at least 32: every
/// participant probes that many participant indices per peer (dds/network.hpp).
int participants_in_graph(const Scenario& scenario);

/// The scenario as host `host` runs it: its address as the interface, every host's address
/// as a peer (after dds.peers), the discovery server's address filled in. The processes stay
/// the whole graph's (the nodes count their peers from it). Throws ConfigError for a host
/// not in hosts:.
Scenario scenario_for_host(Scenario scenario, const std::string& host);

/// The host of the discovery server (the recorder's, else the first host's); "" without hosts.
std::string discovery_host(const Scenario& scenario);

/// The vehicles of the run: {vehicle} alone, or 0..vehicles-1 for a fleet.
std::vector<std::uint32_t> fleet_vehicles(const Scenario& scenario);
/// The seed of this vehicle's random draws (disturbance, sensors, the optimiser's search):
/// the scenario seed for vehicle 0, else a mix of (seed, vehicle). The nominal model's error
/// (uncertainty) is the run's, one model for every vehicle.
std::uint64_t vehicle_seed(const Scenario& scenario);
/// initial and target of this vehicle (offset by vehicle x fleet_offset_m).
InitialSection initial_of(const Scenario& scenario);
TargetSection target_of(const Scenario& scenario);
/// Whether optimiser instance j of the pool solves for `vehicle`: every instance for one
/// vehicle (islands of one search, as without a fleet); with more vehicles than instances,
/// vehicle index i goes to instance i mod K; with more instances, instance j to vehicle index
/// j mod N (islands again).
bool serves(const Scenario& scenario, int instance, std::uint32_t vehicle);
/// How many instances solve for `vehicle` (its islands).
int islands_of(const Scenario& scenario, std::uint32_t vehicle);
/// The vehicle a process entry serves (its `--set vehicle=K`), if it names one.
std::optional<std::uint32_t> process_vehicle(const ProcessConfig& p);
/// The optimiser instance a process entry is (its `--set optimizer.instance=J`), if any.
std::optional<int> process_instance(const ProcessConfig& p);

/// How many processes of the graph run `command` (by file name, e.g. "uvms-controller").
std::size_t processes_in_graph(const Scenario& scenario, std::string_view command);
/// How many processes of the graph run `uvms-recorder` (by command file name). Writers wait for
/// the recorder's readers at start-up, so a recording holds every stream from its first sample.
std::size_t recorders_in_graph(const Scenario& scenario);
/// The uvms/state readers the plant waits for before state 0, besides the optimiser instances:
/// the graph's recorders, observers and controllers (1, its controller, for a plant started
/// by hand with no process list), plus plant.extra_state_readers.
std::size_t state_readers_in_graph(const Scenario& scenario);
/// True if the process runs `uvms-recorder` (by command file name).
bool is_recorder(const ProcessConfig& process);

}  // namespace uvms::config

// uvms-compose: launches a scenario's process graph, watches it, stops it, and writes the
// run folder (resolved scenario, logs, metrics, summary.json). DESIGN.md section 8.
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "config/loader.hpp"
#include "config/metrics.hpp"
#include "config/node_cli.hpp"
#include "deploy/compose/study_runner.hpp"
#include "deploy/compose/supervisor.hpp"
#include "dds/endpoint.hpp"
#include "dds/identity.hpp"
#include "dds/security.hpp"
#include "dds/signals.hpp"
#include "model/model.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "node/node.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace uc = uvms::config;
namespace ud = uvms::dds;
using uvms::compose::Child;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitBadInput = 2;

struct UpOptions {
  std::string scenario;
  std::string out;
  std::vector<std::string> sets;
  std::optional<int> domain;
  double timeout_s = 0;
  bool quiet = false;
  std::string run_id;  // empty: the run folder's name @ the epoch (hosts: see cmd_up)
  std::string host;    // up --host: this host's processes only, one run across hosts
};

const char* state_name(uvms::NodeState s) {
  switch (s) {
    case uvms::NODE_STARTING: return "starting";
    case uvms::NODE_RUNNING: return "running";
    case uvms::NODE_DEGRADED: return "degraded";
    case uvms::NODE_STOPPING: return "stopping";
  }
  return "?";
}

// optimizer.instances copies of the uvms-optimizer entry (none for 0): names NAME, NAME-1, ...,
// each with --set optimizer.instance=j and pinned to one core: the entry's cpus[j % size], or
// by default the machine's last cores (instance 0 on the last one), the spare cores. An entry
// whose args set optimizer.instance itself is one instance, started as given.
uc::Scenario expand_optimizers(uc::Scenario s) {
  std::vector<uc::ProcessConfig> out;
  const int nproc = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  for (const auto& p : s.processes) {
    if (std::filesystem::path(p.command).filename() != "uvms-optimizer" ||
        uc::process_instance(p)) {
      out.push_back(p);  // an entry that names its instance is started as given
      continue;
    }
    for (int j = 0; j < s.optimizer.instances; ++j) {
      uc::ProcessConfig c = p;
      if (j > 0) c.name = p.name + "-" + std::to_string(j);
      c.args.push_back("--set");
      c.args.push_back("optimizer.instance=" + std::to_string(j));
      c.cpus = {p.cpus.empty() ? nproc - 1 - (j % nproc)
                               : p.cpus[static_cast<std::size_t>(j) % p.cpus.size()]};
      out.push_back(std::move(c));
    }
  }
  s.processes = std::move(out);
  return s;
}

// dds.discovery: server: the Fast DDS discovery server as the first process, "discovery"
// (`fastdds discovery`), on the recorder's host; unless the scenario lists a fastdds entry.
uc::Scenario add_discovery_server(uc::Scenario s) {
  if (s.dds.discovery != uc::DiscoveryMode::kServer) return s;
  for (const auto& p : s.processes) {
    if (fs::path(p.command).filename() == "fastdds") return s;
  }
  // On --host, scenario_for_host has filled in dds.discovery_server.
  const uc::NetworkPlan plan = uc::network_plan(s);
  uc::ProcessConfig d;
  d.name = "discovery";
  d.command = "fastdds";
  d.args = {"discovery", "-i", "0", "-l", plan.server_address, "-p",
            std::to_string(plan.server_port)};
  d.wait_ready = false;  // not a uvms node: no health; its clients retry until it answers
  d.sched = uc::SchedPolicy::kOther;
  d.host = uc::discovery_host(s);
  s.processes.insert(s.processes.begin(), d);
  return s;
}

// A fleet (vehicles: N > 1): each uvms-plant, uvms-observer and uvms-controller entry once per
// vehicle, with --set vehicle=k; vehicle 0's keeps the entry's name, vehicle k's is NAME-vK.
// An entry that names its vehicle itself is started as given. One optimiser pool serves all.
uc::Scenario expand_vehicles(uc::Scenario s) {
  if (s.vehicles <= 1) return s;
  std::vector<uc::ProcessConfig> out;
  for (const auto& p : s.processes) {
    const auto exe = fs::path(p.command).filename();
    const bool per_vehicle =
        exe == "uvms-plant" || exe == "uvms-observer" || exe == "uvms-controller";
    if (!per_vehicle || uc::process_vehicle(p)) {
      out.push_back(p);
      continue;
    }
    for (const auto v : uc::fleet_vehicles(s)) {
      uc::ProcessConfig c = p;
      if (v > 0) c.name = p.name + "-v" + std::to_string(v);
      c.args.push_back("--set");
      c.args.push_back("vehicle=" + std::to_string(v));
      out.push_back(std::move(c));
    }
  }
  s.processes = std::move(out);
  return s;
}

// The graph uvms-compose runs: vehicles, optimiser instances, the discovery server, and on
// `--host` that host's network (config::scenario_for_host).
uc::Scenario expand_graph(uc::Scenario s, const std::string& host = "") {
  s = expand_optimizers(expand_vehicles(std::move(s)));
  if (!host.empty()) s = uc::scenario_for_host(std::move(s), host);
  return add_discovery_server(std::move(s));
}

// Whether uvms-compose gives the process the node arguments (--scenario, --metrics, --name).
bool is_uvms_node(const uc::ProcessConfig& p) { return fs::path(p.command).filename() != "fastdds"; }

// Checks that need the file system: executables and the profiles file. Empty if fine.
// DDS Security: what each program may publish and subscribe (its signed permissions), by the
// command's name. Any other program writes its health and reads everything.
struct Grant {
  std::string pub, sub;
};
Grant grant_of(const std::string& command) {
  const std::string all =
      "uvms/state,uvms/command,uvms/estimate,uvms/reference,uvms/gains,uvms/truth,uvms/health";
  const std::string name = fs::path(command).filename().string();
  if (name == "uvms-plant") return {"uvms/state,uvms/truth,uvms/health", "uvms/command,uvms/estimate,uvms/health"};
  if (name == "uvms-observer") return {"uvms/estimate,uvms/health", "uvms/state,uvms/gains,uvms/health"};
  if (name == "uvms-controller") {
    return {"uvms/command,uvms/reference,uvms/health", "uvms/state,uvms/estimate,uvms/gains,uvms/health"};
  }
  if (name == "uvms-optimizer") {
    return {"uvms/gains,uvms/health", "uvms/state,uvms/reference,uvms/estimate,uvms/gains,uvms/health"};
  }
  if (name == "compose") return {"uvms/report", "uvms/health,uvms/report"};
  if (name == "topic") return {"", all};      // uvms-topic: read-only
  if (name == "replay") return {all, ""};     // uvms-bag play: writes what was recorded
  return {"uvms/health", all};                // uvms-recorder, and programs of the user's
}

// The identities of a secured run: every process (by its name) and uvms-compose itself.
std::vector<std::string> security_identities(const uc::Scenario& s) {
  std::vector<std::string> names{"compose"};
  for (const auto& p : s.processes) names.push_back(p.name);
  return names;
}

std::string shell_quote(const std::string& a) {
  std::string q = "'";
  for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// deploy/security/make_security.sh: installed in the share folder, else the source tree.
fs::path security_script() {
  std::error_code ec;
  const auto exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share/uvms/security/make_security.sh";
    if (fs::exists(installed)) return installed;
  }
  return fs::path(UVMS_SOURCE_DIR) / "deploy/security/make_security.sh";
}

// host: only that host's processes need their executables here ("" = every process).
std::vector<std::string> check_environment(const uc::Scenario& s, const std::string& host = "") {
  std::vector<std::string> errors;
  try {
    uc::resolve_data_path(s, s.dds.profiles_file);
  } catch (const std::exception& e) {
    errors.push_back(std::string("dds.profiles_file: ") + e.what());
  }
  const bool any_cyclone =
      s.dds.vendor == uc::DdsVendor::kCyclonedds ||
      std::any_of(s.processes.begin(), s.processes.end(), [](const uc::ProcessConfig& p) {
        return p.vendor == uc::ProcessVendor::kCyclonedds;
      });
  if (any_cyclone) {
    try {
      uc::resolve_cyclone_config(s);
    } catch (const std::exception& e) {
      errors.push_back(std::string("dds.cyclone_config_file: ") + e.what());
    }
  }
  if (s.dds.security == uc::Security::kOn) {
    // One vendor: the two vendors' security plugins do not complete a handshake with each
    // other (Fast DDS 2.9 offers a DH key Cyclone 0.10 cannot decode).
    for (std::size_t i = 0; i < s.processes.size(); ++i) {
      const auto& p = s.processes[i];
      const auto v = p.vendor == uc::ProcessVendor::kDefault ? std::string(uc::enum_name(s.dds.vendor))
                                                             : std::string(uc::enum_name(p.vendor));
      if (v != uc::enum_name(s.dds.vendor)) {
        errors.push_back("dds.security: on needs one DDS vendor for the whole graph (the Fast DDS "
                         "and Cyclone DDS security plugins do not complete a handshake), but "
                         "processes[" + std::to_string(i) + "] '" + p.name + "' runs on " + v +
                         " and the graph on " + std::string(uc::enum_name(s.dds.vendor)));
        break;
      }
    }
    if (s.dds.security_dir.empty()) {
      errors.push_back("dds.security: on needs dds.security_dir (make one with uvms-compose "
                       "security init DIR --scenario FILE)");
    } else {
      for (const auto& name : security_identities(s)) {
        try {
          ud::security_files(s.dds.security_dir, name);
        } catch (const std::exception& e) {
          errors.push_back(std::string("dds.security_dir: ") + e.what());
          break;
        }
      }
    }
  }
  for (std::size_t i = 0; i < s.processes.size(); ++i) {
    const auto& p = s.processes[i];
    if (!host.empty() && p.host != host) continue;
    if (!uvms::compose::find_executable(p.command)) {
      errors.push_back("processes[" + std::to_string(i) + "].command: '" + p.command +
                       "' not found (looked beside uvms-compose and on PATH)");
    }
    for (int cpu : p.cpus) {
      if (cpu >= static_cast<int>(std::thread::hardware_concurrency())) {
        errors.push_back("processes[" + std::to_string(i) + "].cpus: CPU " + std::to_string(cpu) +
                         " does not exist (this machine has " +
                         std::to_string(std::thread::hardware_concurrency()) + ")");
      }
    }
  }
  return errors;
}

int cmd_validate(const std::string& file, const std::vector<std::string>& sets) {
  const uc::Scenario s = expand_graph(uc::load_scenario(file, sets));
  auto errors = check_environment(s);
  // The model parameter file, read as strictly as the nodes read it (and the model built
  // from it, which checks positive definiteness).
  try {
    const uvms::model::ModelParams truth = uvms::model::load_model_params(s);
    const uvms::model::Model m(truth);
    const uvms::model::Model nominal(uvms::model::nominal_params(truth, s));
  } catch (const std::exception& e) {
    errors.push_back(e.what());
  }
  for (const auto& e : errors) std::fprintf(stderr, "%s: %s\n", file.c_str(), e.c_str());
  if (!errors.empty()) return kExitBadInput;
  std::string names;
  for (const auto& p : s.processes) names += (names.empty() ? "" : ", ") + p.name;
  std::printf("%s: ok (%zu processes%s%s)\n", file.c_str(), s.processes.size(),
              names.empty() ? "" : ": ", names.c_str());
  return kExitOk;
}

// What uvms-compose knows of each node from uvms/health.
struct NodeHealth {
  uvms::NodeState state = uvms::NODE_STARTING;
  std::int32_t pid = 0;
  std::int64_t t_ns = 0;
  std::string text;
  std::chrono::steady_clock::time_point seen{};  // when its last health sample arrived
};

// A process of another host, as its uvms-compose reported it (uvms/report).
struct RemoteProcess {
  uc::ProcessConfig config;
  bool reported = false;
  bool finished = false;
  int exit_code = -1;
  std::uint32_t restarts = 0;
  std::string metrics;
  std::string host_outcome;  // its host's part of the run, once ended
  bool lost_said = false;
  bool end_said = false;
};

class Run {
 public:
  Run(const UpOptions& o, uc::Scenario s) : o_(o), s_(std::move(s)) {}

  int up() {
    prepare_folder();
    if (s_.processes.empty()) {
      std::printf("uvms-compose: the scenario lists no processes: nothing to run\n");
      write_summary("empty");
      return kExitOk;
    }
    t0_ = std::chrono::steady_clock::now();
    // The common origin of every realtime loop's grid (CLOCK_MONOTONIC, ns).
    epoch_ns_ = std::chrono::duration_cast<std::chrono::nanoseconds>(t0_.time_since_epoch()).count();
    ud::Participant participant(
        {.domain = s_.dds.domain,
         .vendor = s_.dds.vendor == uc::DdsVendor::kCyclonedds ? ud::Vendor::kCyclonedds
                                                                : ud::Vendor::kFastdds,
         .profiles_file = s_.dds.profiles_file,
         .cyclone_config_file = s_.dds.cyclone_config_file,
         .profile = s_.dds.participant_profile,
         .name = "uvms-compose",
         .user_data = ud::to_user_data({run_id(), "compose"}),
         .security_dir = s_.dds.security == uc::Security::kOn
                             ? fs::absolute(s_.dds.security_dir)
                             : fs::path(),
         .security_identity = "compose",
         .network = uvms::node::network_options(s_)});
    // Only this run's nodes (their USER_DATA identity, node/intake.hpp) speak for the run: a
    // foreign participant's health could otherwise end it or hold it open.
    const std::string run = run_id();
    const auto of_run = [&participant, run](const ud::SampleMeta& meta) {
      const auto data = participant.peer_user_data(meta.writer);
      const auto id = data ? ud::parse_user_data(*data) : std::nullopt;
      return id && id->run == run;
    };
    ud::Reader<uvms::Health> health(
        participant, ud::topics::kHealth, ud::topics::kHealth.reader_all_profile, {},
        [of_run](const uvms::Health&, const ud::SampleMeta& meta) { return of_run(meta); });
    health_ = &health;
    // A run across hosts: every host's uvms-compose reports its processes on uvms/report.
    std::optional<ud::Writer<uvms::Report>> reports_out;
    std::optional<ud::Reader<uvms::Report>> reports_in;
    if (multi()) {
      reports_out.emplace(participant, ud::topics::kReport);
      reports_in.emplace(participant, ud::topics::kReport, ud::topics::kReport.reader_all_profile,
                         ud::EndpointOptions{},
                         // By the run id in the sample: a host's uvms-compose may have left
                         // (and its USER_DATA with it) by the time its last reports are taken.
                         [run](const uvms::Report& r, const ud::SampleMeta&) {
                           return r.run().to_string() == run;
                         });
      reports_out_ = &*reports_out;
      reports_in_ = &*reports_in;
    }
    // Across hosts the participant stays up after Ctrl-C: this host's reports must still reach
    // the others (the loops below poll the signal every 100 ms anyway).
    ud::ShutdownSignals signals([&](int) {
      if (!multi()) participant.shutdown();
    });
    signals_ = &signals;
    say("run folder " + out_.string() + ", DDS domain " + std::to_string(s_.dds.domain) +
        (multi() ? ", host " + o_.host + " of a run across hosts (id " + run + ")" : ""));
    resolve_scheduling();

    std::string outcome = start_all();
    if (outcome.empty()) outcome = watch();
    clear_progress();
    // Recorders last: they hear every sample the other nodes write until they exit; the
    // discovery server after them.
    uvms::compose::stop_all(children_, [&](const std::string& m) { say(m); },
                            [](const Child& c) {
                              return !uc::is_recorder(c.config) && is_uvms_node(c.config);
                            });
    if (multi()) {
      publish_reports();
      // The recorder's host: the other hosts' processes write until they exit, and their
      // reports carry the metrics that summary.json merges.
      if (main_host()) wait_for_remote(outcome);
    }
    uvms::compose::stop_all(children_, [&](const std::string& m) { say(m); },
                            [](const Child& c) { return is_uvms_node(c.config); });
    uvms::compose::stop_all(children_, [&](const std::string& m) { say(m); });
    if (multi()) {
      publish_reports(outcome);
      if (!main_host() && !reports_out_->wait_for_acknowledgments(10s)) {
        say("warning: the recorder's host did not acknowledge this host's reports within 10 s");
      }
      if (main_host()) adopt_remote();
    }
    poll_health();
    render_plots();
    const int rc = outcome == "completed"  ? kExitOk
                   : outcome == "sigint"   ? 130
                   : outcome == "sigterm"  ? 143
                                           : kExitFailed;
    write_summary(outcome);
    say("run " + outcome + " after " + fmt(wall_s(), 1) + " s; summary " +
        (out_ / "summary.json").string());
    return rc;
  }

 private:
  // up --host: one host of a run across hosts (DESIGN.md section 10.6).
  bool multi() const { return !o_.host.empty(); }
  // The recorder's host holds run.db and the merged summary.json.
  bool main_host() const { return multi() && o_.host == uc::discovery_host(s_); }

  // This host's processes on uvms/report: their state and metrics, for the other hosts.
  // outcome: this host's part of the run once it has ended ("" while it runs).
  void publish_reports(const std::string& outcome = "") {
    uvms::Report r;
    r.run(run_id());
    r.host(o_.host);
    r.outcome(outcome);
    for (const auto& c : children_) {
      r.node(c.config.name);
      r.finished(c.finished || (c.pid <= 0 && c.exit_code.has_value()));
      r.exit_code(c.exit_code ? *c.exit_code : -1);
      r.restarts(static_cast<std::uint32_t>(c.restarts));
      std::string metrics;
      const fs::path mf = out_ / "metrics" / (c.config.name + ".json");
      if (fs::exists(mf)) {
        try {
          metrics = uc::read_json_file(mf).dump();
        } catch (const std::exception& e) {
          say("warning: " + mf.string() + " unreadable (" + e.what() + "); reported without");
        }
      }
      if (metrics.size() > 16000) {
        say("warning: " + c.config.name + "'s metrics (" + std::to_string(metrics.size()) +
            " bytes) exceed uvms/report's 16000: reported without");
        metrics.clear();
      }
      r.metrics(metrics);
      reports_out_->write(r);
    }
  }

  void take_reports() {
    reports_in_->take_all([&](const uvms::Report& r) {
      const auto it = remote_.find(r.node().to_string());
      if (it == remote_.end()) return;  // this host's own, or a process of no host
      auto& p = it->second;
      p.reported = true;
      p.finished = r.finished();
      p.exit_code = r.exit_code();
      p.restarts = r.restarts();
      p.host_outcome = r.outcome().to_string();
      if (r.metrics().size() > 0) p.metrics = r.metrics().to_string();
    });
  }

  // The run ends when every ends_run process (a fleet's plants; of every host) has finished.
  bool all_ends_run_finished() const {
    for (const auto& c : children_) {
      if (c.config.ends_run && !(c.finished && c.exit_code && *c.exit_code == 0)) return false;
    }
    for (const auto& [name, p] : remote_) {
      if (p.config.ends_run && !(p.finished && p.exit_code == 0)) return false;
    }
    return true;
  }

  // The other hosts' processes, during the run: an outcome when one of them ends it.
  std::string remote_outcome() {
    take_reports();
    const auto now = std::chrono::steady_clock::now();
    const auto lost_after = std::chrono::duration<double>(s_.dds.liveness_timeout_s + 1.0);
    for (auto& [name, p] : remote_) {
      if (p.finished) {
        if (p.exit_code == 0 && p.config.ends_run && !p.end_said) {
          p.end_said = true;
          say(name + " finished on host " + p.config.host);
          if (all_ends_run_finished()) return "completed";
        }
        // Its host stopped its part (Ctrl-C, a failure, a timeout): the run ends here too.
        if (!p.host_outcome.empty() && p.host_outcome != "completed" && !p.lost_said) {
          p.lost_said = true;
          say("host " + p.config.host + " ended its part of the run (" + p.host_outcome + ")");
          return "peer_stopped";
        }
        if (p.exit_code != 0 && p.config.required && !p.lost_said) {
          p.lost_said = true;
          say(name + " on host " + p.config.host + " ended with code " +
              std::to_string(p.exit_code));
          return "failed";
        }
        continue;
      }
      // Gone without a report: its host stopped (Ctrl-C) or was cut off. Seen through DDS:
      // its health heartbeats stopped for longer than the liveness timeout.
      const auto it = nodes_.find(name);
      if (it != nodes_.end() && now - it->second.seen > lost_after && !p.lost_said &&
          p.config.required) {
        p.lost_said = true;
        say(name + " on host " + p.config.host + " is gone: no health for " +
            fmt(std::chrono::duration<double>(now - it->second.seen).count(), 1) +
            " s and no report from its host");
        return "peer_lost";
      }
    }
    return "";
  }

  // Waits for every other host's processes to have ended (their final reports).
  void wait_for_remote(const std::string& outcome) {
    const auto deadline =
        std::chrono::steady_clock::now() + (outcome == "completed" ? 60s : 15s);
    auto pending = [&] {
      std::size_t n = 0;
      for (const auto& [name, p] : remote_) n += p.finished || p.lost_said ? 0 : 1;
      return n;
    };
    if (pending() > 0) say("waiting for the other hosts' processes to end");
    while (pending() > 0 && std::chrono::steady_clock::now() < deadline &&
           !signals_->requested()) {
      reports_in_->wait(100ms);
      take_reports();
    }
    take_reports();
    for (const auto& [name, p] : remote_) {
      if (!p.finished) say("warning: no final report of " + name + " from host " + p.config.host);
    }
  }

  // The other hosts' processes into this run folder: their metrics files and entries of
  // summary.json's processes (pid -1: not ours to stop).
  void adopt_remote() {
    take_reports();
    for (const auto& [name, p] : remote_) {
      Child c;
      c.config = p.config;
      c.finished = p.finished;
      if (p.reported && p.exit_code >= 0) c.exit_code = p.exit_code;
      c.restarts = static_cast<int>(p.restarts);
      const fs::path mf = out_ / "metrics" / (name + ".json");
      if (!p.metrics.empty()) {
        try {
          uc::write_json_atomically(mf, nlohmann::json::parse(p.metrics));
        } catch (const std::exception& e) {
          say("warning: " + name + "'s reported metrics are not JSON (" + e.what() + ")");
        }
      }
      children_.push_back(std::move(c));
    }
  }

  static std::string fmt(double v, int digits) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
    return buf;
  }
  double wall_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  void say(const std::string& m) {
    clear_progress();
    std::printf("uvms-compose: %s\n", m.c_str());
    std::fflush(stdout);
  }
  void clear_progress() {
    if (progress_shown_) {
      std::printf("\r\x1b[K");
      progress_shown_ = false;
    }
  }

  void prepare_folder() {
    out_ = o_.out.empty() ? fs::path("runs") / ((s_.name.empty() ? s_.source_file.stem().string()
                                                                 : s_.name) +
                                                "-" + uvms::compose::local_time("%Y%m%d-%H%M%S"))
                          : fs::path(o_.out);
    out_ = fs::absolute(out_);
    fs::create_directories(out_ / "logs");
    fs::create_directories(out_ / "metrics");
    // Every child gets this file: absolute paths, the domain in force, nothing left implicit.
    s_.dds.domain = uc::resolve_domain(o_.domain, s_);
    s_.dds.profiles_file = uc::resolve_data_path(s_, s_.dds.profiles_file).string();
    try {  // needed only by Cyclone participants (checked by validate when there are any)
      s_.dds.cyclone_config_file = uc::resolve_cyclone_config(s_).string();
    } catch (const uc::ConfigError&) {
    }
    // The model file and the nominal model's factors, drawn once here so every process uses
    // the same ones. A scenario whose file cannot be found still runs (its processes may not
    // need the model; those that do fail on the same lookup); a broken file stops the run.
    std::optional<fs::path> params_file;
    try {
      params_file = uc::resolve_data_path(s_, s_.model.params_file);
    } catch (const uc::ConfigError& e) {
      say(std::string("warning: model.params_file: ") + e.what() +
          "; the nominal-model factors are left to each process");
    }
    if (params_file) {
      s_.model.params_file = fs::absolute(*params_file).lexically_normal().string();
      if (s_.uncertainty.enabled && s_.uncertainty.factors.empty()) {
        const uvms::model::ModelParams truth = uvms::model::load_model_params(*params_file);
        s_.uncertainty.factors = uvms::model::draw_uncertainty(truth, s_.uncertainty, s_.seed);
        s_.uncertainty.seed = uvms::model::uncertainty_seed(s_.uncertainty, s_.seed);
      }
    }
    resolved_ = out_ / "scenario.resolved.yaml";
    std::ofstream(resolved_) << "# resolved by uvms-compose from " << s_.source_file.string()
                             << "\n" << uc::to_yaml(s_);
    for (const auto& p : s_.processes) {
      if (multi() && p.host != o_.host) {
        remote_[p.name].config = p;
        fs::remove(out_ / "metrics" / (p.name + ".json"));
        continue;
      }
      Child c;
      c.config = p;
      c.executable = *uvms::compose::find_executable(p.command);  // checked by validate
      c.argv = {c.executable.string()};
      c.argv.insert(c.argv.end(), p.args.begin(), p.args.end());
      if (fs::path(p.command).filename() == "fastdds" && p.name == "discovery") {
        // The server on its clients' interfaces (dds/network.hpp, fastdds_server_xml).
        const fs::path xml = out_ / "discovery_server.xml";
        std::ofstream(xml) << ud::fastdds_server_xml(uvms::node::network_options(s_));
        c.argv.push_back("-x");
        c.argv.push_back(xml.string());
      }
      if (is_uvms_node(p)) {
        for (const auto& a :
             {std::string("--scenario"), resolved_.string(), std::string("--metrics"),
              (out_ / "metrics" / (p.name + ".json")).string(), std::string("--name"), p.name}) {
          c.argv.push_back(a);
        }
      }
      if (is_uvms_node(p) && p.vendor != uc::ProcessVendor::kDefault) {
        c.argv.push_back("--set");
        c.argv.push_back("dds.vendor=" + std::string(uc::enum_name(p.vendor)));
      }
      c.log = out_ / "logs" / (p.name + ".log");
      fs::remove(out_ / "metrics" / (p.name + ".json"));
      children_.push_back(std::move(c));
    }
  }

  std::vector<std::string> child_env() const {
    // Across hosts, the grid's origin is 0: the namespaces of one machine share
    // CLOCK_MONOTONIC, so their loops keep one grid (separate machines have no common one).
    return {"UVMS_DOMAIN=" + std::to_string(s_.dds.domain), "UVMS_RUN_DIR=" + out_.string(),
            "UVMS_EPOCH_NS=" + std::to_string(multi() ? 0 : epoch_ns_),
            "UVMS_RUN_ID=" + run_id()};
  }

  // The run's id in every node's DDS identity (node/intake.hpp): the run folder's name and
  // the epoch, so that two runs on one domain (by mistake) never take each other's samples.
  std::string run_id() const {
    if (!o_.run_id.empty()) return o_.run_id;
    return out_.filename().string() + "@" + std::to_string(epoch_ns_);
  }

  // Each child's policy (sched: auto resolved by role). Where SCHED_FIFO is refused, one
  // warning line, and the real-time processes run on other.
  void resolve_scheduling() {
    bool wants_realtime = false;
    for (auto& c : children_) {
      c.sched = uc::resolve_sched(c.config);
      // In lockstep the loop waits for the gains: an optimiser on idle would starve behind the
      // other nodes (a fleet keeps both cores busy while some vehicles wait for their gains).
      if (s_.clock == uc::Clock::kLockstep && c.config.sched == uc::SchedPolicy::kAuto &&
          c.sched.policy == uc::SchedPolicy::kIdle) {
        c.sched = {};
      }
      wants_realtime |= c.sched.policy == uc::SchedPolicy::kFifo ||
                        c.sched.policy == uc::SchedPolicy::kRr;
    }
    if (!wants_realtime) return;
    if (const int err = uvms::compose::probe_realtime(); err != 0) {
      say(std::string("warning: SCHED_FIFO refused (") + std::strerror(err) +
          "; it needs root or CAP_SYS_NICE and a real-time budget): the fifo and rr processes "
          "run on other");
      for (auto& c : children_) {
        if (c.sched.policy == uc::SchedPolicy::kFifo || c.sched.policy == uc::SchedPolicy::kRr) {
          c.sched = {};
        }
      }
    }
  }

  void poll_health() {
    health_->take_all([&](const uvms::Health& h) {
      auto& n = nodes_[h.node().to_string()];
      n.state = h.node_state();
      n.pid = h.pid();
      n.t_ns = h.t_ns();
      n.text = h.text().to_string();
      n.seen = std::chrono::steady_clock::now();
    });
  }

  // "" when the child is up (or need not be waited for); an outcome otherwise.
  std::string wait_ready(Child& c) {
    if (!c.config.wait_ready) return "";
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(c.config.ready_timeout_s));
    while (std::chrono::steady_clock::now() < deadline) {
      if (signals_->requested()) return signal_outcome();
      poll_health();
      const auto it = nodes_.find(c.config.name);
      if (it != nodes_.end() && it->second.pid == c.pid &&
          (it->second.state == uvms::NODE_RUNNING || it->second.state == uvms::NODE_DEGRADED)) {
        return "";
      }
      if (uvms::compose::reap(c)) {
        say(c.config.name + " exited with code " + std::to_string(*c.exit_code) +
            " before it was ready; see " + c.log.string());
        return "failed";
      }
      health_->wait(50ms);
    }
    say(c.config.name + " did not report running within " + fmt(c.config.ready_timeout_s, 1) +
        " s; see " + c.log.string());
    return "failed";
  }

  // Outcomes of up: completed, failed, sigint, sigterm, timeout; across hosts also
  // peer_stopped (another host ended its part early: Ctrl-C, a failure) and peer_lost (another
  // host's processes vanished without a report: their health stopped for the liveness timeout).
  std::string signal_outcome() const {
    return signals_->signal() == SIGTERM ? "sigterm" : "sigint";
  }

  std::string start_all() {
    for (auto& c : children_) {
      if (signals_->requested()) return signal_outcome();
      uvms::compose::spawn(c, child_env());
      say("started " + c.config.name + " (pid " + std::to_string(c.pid) + ")");
      if (auto r = wait_ready(c); !r.empty()) return r;
    }
    return "";
  }

  // Handles an exited child; returns an outcome if the run ends.
  std::string on_exit(Child& c) {
    const int code = *c.exit_code;
    const std::string how = c.exit_signal ? "was killed by signal " + std::to_string(*c.exit_signal)
                                          : "exited with code " + std::to_string(code);
    if (code == 0) {
      c.finished = true;
      say(c.config.name + " finished");
      return c.config.ends_run && all_ends_run_finished() ? "completed" : "";
    }
    if (c.config.restart == uc::RestartPolicy::kOnFailure && c.restarts < c.config.max_restarts) {
      ++c.restarts;
      say(c.config.name + " " + how + ": restarting (" + std::to_string(c.restarts) + "/" +
          std::to_string(c.config.max_restarts) + ")");
      uvms::compose::spawn(c, child_env());
      return "";
    }
    c.finished = true;
    say(c.config.name + " " + how + "; see " + c.log.string());
    return c.config.required ? "failed" : "";
  }

  void show_progress() {
    std::int64_t t_ns = 0;
    std::string states;
    for (const auto& c : children_) {
      const auto it = nodes_.find(c.config.name);
      const char* st = c.pid <= 0 ? (c.finished ? "done" : "down")
                       : it == nodes_.end() ? "starting"
                                            : state_name(it->second.state);
      if (it != nodes_.end()) t_ns = std::max(t_ns, it->second.t_ns);
      states += " " + c.config.name + ":" + st;
    }
    const double sim = static_cast<double>(t_ns) * 1e-9, wall = wall_s();
    std::string line = "sim " + fmt(sim, 1) + "/" + fmt(s_.duration_s, 1) + " s  wall " +
                       fmt(wall, 1) + " s  x" + fmt(wall > 0 ? sim / wall : 0.0, 2) + " " + states;
    if (o_.quiet) return;
    if (isatty(STDOUT_FILENO)) {
      std::printf("\r\x1b[K%s", line.c_str());
      progress_shown_ = true;
    } else if (wall - last_line_s_ >= 10.0) {
      std::printf("uvms-compose: %s\n", line.c_str());
      last_line_s_ = wall;
    }
    std::fflush(stdout);
  }

  std::string watch() {
    auto next_progress = std::chrono::steady_clock::now();
    for (;;) {
      if (signals_->requested()) return signal_outcome();
      poll_health();
      bool any_alive = false;
      for (auto& c : children_) {
        if (c.pid > 0 && uvms::compose::reap(c)) {
          auto r = on_exit(c);
          if (multi()) publish_reports();  // the other hosts learn of it at once
          if (!r.empty()) return r;
        }
        any_alive = any_alive || c.pid > 0;
      }
      if (!any_alive) return "completed";
      if (multi()) {
        if (auto r = remote_outcome(); !r.empty()) return r;
      }
      if (o_.timeout_s > 0 && wall_s() > o_.timeout_s) {
        say("wall-clock timeout of " + fmt(o_.timeout_s, 1) + " s reached");
        return "timeout";
      }
      if (std::chrono::steady_clock::now() >= next_progress) {
        show_progress();
        next_progress += 1s;
      }
      health_->wait(100ms);
    }
  }

  // recorder.plots: DIR/plots/ from DIR/run.db with uvms-bag plot (log in logs/plots.log).
  void render_plots() {
    const fs::path db = out_ / "run.db";
    if (!s_.recorder.plots || !fs::exists(db)) return;
    const auto bag = uvms::compose::find_executable("uvms-bag");
    if (!bag) {
      say("warning: recorder.plots: uvms-bag not found; no plots");
      return;
    }
    const std::string cmd = shell_quote(bag->string()) + " plot " + shell_quote(db.string()) +
                            " --out " + shell_quote((out_ / "plots").string()) + " >" +
                            shell_quote((out_ / "logs" / "plots.log").string()) + " 2>&1";
    say("rendering plots into " + (out_ / "plots").string());
    const int rc = std::system(cmd.c_str());
    plots_ = rc == 0 ? (out_ / "plots").string() : "failed: see logs/plots.log";
    if (rc != 0) say("warning: plots failed; see " + (out_ / "logs" / "plots.log").string());
  }

  void write_summary(const std::string& outcome) {
    nlohmann::json j = nlohmann::json::object();
    j["scenario"] = s_.name.empty() ? s_.source_file.stem().string() : s_.name;
    j["clock"] = s_.clock == uc::Clock::kLockstep ? "lockstep" : "realtime";
    j["seed"] = s_.seed;
    j["vehicle"] = s_.vehicle;
    j["domain"] = s_.dds.domain;
    j["outcome"] = outcome;
    j["wall_s"] = children_.empty() ? 0.0 : wall_s();
    if (multi()) {
      j["host"] = o_.host;
      j["run_id"] = run_id();
      if (main_host()) {
        for (const auto& h : s_.hosts) {
          auto& e = j["hosts"][h.name];
          e["address"] = h.address;
          e["processes"] = nlohmann::json::array();
          for (const auto& p : s_.processes) {
            if (p.host == h.name) e["processes"].push_back(p.name);
          }
        }
      } else {
        j["merged_into"] = uc::discovery_host(s_);  // that host's summary.json has the run
      }
    }
    j["processes"] = nlohmann::json::object();
    j["nodes"] = nlohmann::json::object();
    bool deterministic = s_.clock == uc::Clock::kLockstep;
    // A node's "summary" block holds the run figures it owns (DESIGN.md section 8).
    const auto merge = [&](nlohmann::json& into, const nlohmann::json& block) {
      for (auto& [k, v] : block.items()) {
        if (k == "deterministic") {
          deterministic = deterministic && v.is_boolean() && v.get<bool>();
        } else if ((k == "degraded_steps" || k == "deadline_misses") && v.is_number() &&
                   into.contains(k) && into[k].is_number()) {
          into[k] = into[k].get<std::uint64_t>() + v.get<std::uint64_t>();  // counted per node
        } else {
          into[k] = v;
        }
      }
    };
    // A fleet: the top level is vehicle 0's (and the pool's, the recorder's), as without one;
    // each vehicle's own figures under vehicles[i].
    const auto fleet = uc::fleet_vehicles(s_);
    std::map<std::uint32_t, nlohmann::json> per_vehicle;
    for (const auto& c : children_) {
      auto& p = j["processes"][c.config.name];
      p["exit_code"] = c.exit_code ? nlohmann::json(*c.exit_code) : nlohmann::json(nullptr);
      p["restarts"] = c.restarts;
      if (c.exit_signal) p["signal"] = *c.exit_signal;
      const fs::path mf = out_ / "metrics" / (c.config.name + ".json");
      if (!fs::exists(mf)) {
        p["metrics"] = "missing";
        continue;
      }
      try {
        nlohmann::json m = uc::read_json_file(mf);
        if (m.contains("summary") && m["summary"].is_object()) {
          const auto v = uc::process_vehicle(c.config);
          if (!v || *v == fleet.front()) merge(j, m["summary"]);
          if (v && fleet.size() > 1) merge(per_vehicle[*v], m["summary"]);
        }
        j["nodes"][c.config.name] = std::move(m);
      } catch (const std::exception& e) {
        p["metrics"] = std::string("unreadable: ") + e.what();
      }
      if (c.restarts > 0) deterministic = false;
    }
    j["deterministic"] = deterministic && outcome == "completed";
    if (fleet.size() > 1) {
      // vehicles: each vehicle's figures; fleet: their totals (sums of counts, worst errors).
      nlohmann::json list = nlohmann::json::array();
      nlohmann::json f = {{"vehicles", fleet.size()}};
      std::uint64_t steps = 0, degraded = 0, misses = 0, updates = 0, saturated = 0;
      double rms_max = 0, err_max = 0, rms_sum = 0;
      for (const auto v : fleet) {
        nlohmann::json e = per_vehicle[v];
        e["vehicle"] = v;
        const auto num = [&](const char* k) {
          return e.contains(k) && e[k].is_number() ? e[k].get<double>() : 0.0;
        };
        steps += static_cast<std::uint64_t>(num("steps"));
        degraded += static_cast<std::uint64_t>(num("degraded_steps"));
        misses += static_cast<std::uint64_t>(num("deadline_misses"));
        updates += static_cast<std::uint64_t>(num("gains_updates"));
        saturated += static_cast<std::uint64_t>(num("saturated_steps"));
        rms_max = std::max(rms_max, num("ee_error_rms_m"));
        rms_sum += num("ee_error_rms_m");
        err_max = std::max(err_max, num("ee_error_max_m"));
        list.push_back(std::move(e));
      }
      f["steps"] = steps;
      f["degraded_steps"] = degraded;
      f["deadline_misses"] = misses;
      f["gains_updates"] = updates;
      f["saturated_steps"] = saturated;
      f["ee_error_rms_m_mean"] = rms_sum / static_cast<double>(fleet.size());
      f["ee_error_rms_m_max"] = rms_max;
      f["ee_error_max_m"] = err_max;
      j["vehicles"] = std::move(list);
      j["fleet"] = std::move(f);
    }
    // rejected: every node's refused samples (metrics "rejected", node/intake.hpp), summed per
    // topic and reason, with the total.
    {
      nlohmann::json rej = nlohmann::json::object();
      std::uint64_t total = 0;
      for (const auto& [node, m] : j["nodes"].items()) {
        if (!m.contains("rejected") || !m["rejected"].is_object()) continue;
        for (const auto& [topic, reasons] : m["rejected"].items()) {
          for (const auto& [reason, n] : reasons.items()) {
            auto& t = rej[topic][reason];
            t = (t.is_number() ? t.get<std::uint64_t>() : 0) + n.get<std::uint64_t>();
            total += n.get<std::uint64_t>();
          }
        }
      }
      rej["total"] = total;
      j["rejected"] = rej;
    }
    // topics: published (the writers' own counters, from each node's metrics) beside recorded
    // and lost (the recorder's); the two must agree for every topic both know.
    for (const auto& [node, m] : j["nodes"].items()) {
      if (!m.contains("published") || !m["published"].is_object()) continue;
      for (const auto& [topic, n] : m["published"].items()) {
        auto& t = j["topics"][topic];
        const std::uint64_t before =
            t.is_object() && t.contains("published") ? t["published"].get<std::uint64_t>() : 0;
        t["published"] = before + n.get<std::uint64_t>();
      }
    }
    if (j.contains("topics")) {
      nlohmann::json mismatches = nlohmann::json::array();
      for (const auto& [topic, t] : j["topics"].items()) {
        if (t.contains("published") && t.contains("recorded") &&
            t["published"] != t["recorded"]) {
          mismatches.push_back(topic + ": published " + t["published"].dump() + ", recorded " +
                               t["recorded"].dump());
        }
      }
      j["recording_check"] = {{"ok", mismatches.empty()}, {"mismatches", mismatches}};
    }
    if (!plots_.empty()) j["plots"] = plots_;
    uc::write_json_atomically(out_ / "summary.json", j);
  }

  UpOptions o_;
  uc::Scenario s_;
  fs::path out_;
  fs::path resolved_;
  std::vector<Child> children_;
  std::map<std::string, NodeHealth> nodes_;
  ud::Reader<uvms::Health>* health_ = nullptr;
  ud::Writer<uvms::Report>* reports_out_ = nullptr;
  ud::Reader<uvms::Report>* reports_in_ = nullptr;
  std::map<std::string, RemoteProcess> remote_;
  ud::ShutdownSignals* signals_ = nullptr;
  std::int64_t epoch_ns_ = 0;
  std::chrono::steady_clock::time_point t0_{};
  bool progress_shown_ = false;
  double last_line_s_ = -1e9;
  std::string plots_;
};

// Problems of SCENARIO with SETS, as one-line messages (empty if it can run).
std::vector<std::string> scenario_problems(const std::string& scenario, const std::vector<std::string>& sets) {
  try {
    return check_environment(expand_graph(uc::load_scenario(scenario, sets)));
  } catch (const uc::ConfigError& e) {
    return {e.what()};
  }
}

struct SecurityInitOptions {
  std::string dir;
  std::string scenario;
  std::vector<std::string> sets;
  std::vector<std::string> identities;  // NAME:PUB,..:SUB,..
};

// uvms-compose security init: the CA, an identity and permissions per participant of the
// scenario's graph (and uvms-compose, uvms-topic as "topic", uvms-bag play as "replay"), and
// the governance, with openssl (deploy/security/make_security.sh).
int cmd_security_init(const SecurityInitOptions& o) {
  std::vector<std::pair<std::string, Grant>> ids;
  if (!o.scenario.empty()) {
    const uc::Scenario s = expand_graph(uc::load_scenario(o.scenario, o.sets));
    for (const auto& p : s.processes) ids.emplace_back(p.name, grant_of(p.command));
  } else {
    // The nodes of the shipped scenarios, with up to 8 optimiser instances.
    for (const char* n : {"plant", "observer", "controller", "recorder"}) {
      ids.emplace_back(n, grant_of(std::string("uvms-") + n));
    }
    ids.emplace_back("optimizer", grant_of("uvms-optimizer"));
    for (int j = 1; j < 8; ++j) ids.emplace_back("optimizer-" + std::to_string(j), grant_of("uvms-optimizer"));
  }
  for (const char* n : {"compose", "topic", "replay"}) ids.emplace_back(n, grant_of(n));
  std::string cmd = shell_quote(security_script().string()) + " " + shell_quote(o.dir);
  for (const auto& [name, g] : ids) cmd += " " + shell_quote(name + ":" + g.pub + ":" + g.sub);
  for (const auto& spec : o.identities) {
    if (std::count(spec.begin(), spec.end(), ':') != 2) {
      std::fprintf(stderr, "uvms-compose: --identity '%s': expected NAME:PUBLISH,..:SUBSCRIBE,..\n",
                   spec.c_str());
      return kExitBadInput;
    }
    cmd += " " + shell_quote(spec);
  }
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    std::fprintf(stderr, "uvms-compose: security init failed (%s)\n", security_script().c_str());
    return kExitFailed;
  }
  std::printf("uvms-compose: run with --set dds.security=on --set dds.security_dir=%s\n",
              o.dir.c_str());
  return kExitOk;
}

// The id of a run across hosts, the same on every host without --run-id: the scenario's
// name, domain and a hash of its file and --set overrides (FNV-1a).
std::string shared_run_id(const UpOptions& o, const uc::Scenario& s) {
  std::ifstream in(o.scenario, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& set : o.sets) text += "\n--set " + set;
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : text) h = (h ^ ch) * 1099511628211ull;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return (s.name.empty() ? s.source_file.stem().string() : s.name) + "-d" +
         std::to_string(s.dds.domain) + "-" + buf;
}

int cmd_up(const UpOptions& given) {
  UpOptions o = given;
  uc::Scenario s = expand_graph(uc::load_scenario(o.scenario, o.sets), o.host);
  if (!o.host.empty() && o.run_id.empty()) {
    s.dds.domain = uc::resolve_domain(o.domain, s);
    o.run_id = shared_run_id(o, s);
  }
  const auto errors = check_environment(s, o.host);
  for (const auto& e : errors) std::fprintf(stderr, "uvms-compose: %s: %s\n", o.scenario.c_str(), e.c_str());
  if (!errors.empty()) return kExitBadInput;
  Run run(o, std::move(s));
  return run.up();
}

}  // namespace

int main(int argc, char** argv) {
  ud::ShutdownSignals::block();  // before any thread exists
  CLI::App app{"uvms-compose: run a UVMS scenario's process graph over DDS", "uvms-compose"};
  app.require_subcommand(1);
  UpOptions up;
  auto* up_cmd = app.add_subcommand("up", "start every process of SCENARIO, watch, stop, summarise");
  up_cmd->add_option("scenario", up.scenario, "scenario YAML file")->required();
  up_cmd->add_option("--out", up.out, "run folder (default runs/NAME-TIMESTAMP)");
  up_cmd->add_option("--run-id", up.run_id,
                     "the run's id in every node's DDS identity (default: the run folder's name "
                     "@ the start time); a participant of another run is a foreign writer");
  up_cmd->add_option("--set", up.sets, "override a scenario key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  up_cmd->add_option("--domain", up.domain, "DDS domain (over UVMS_DOMAIN over dds.domain)")
      ->check(CLI::Range(0, 232));
  up_cmd->add_option("--timeout", up.timeout_s, "stop the run after S wall-clock seconds (0: none)");
  up_cmd->add_flag("--quiet", up.quiet, "no progress line");
  up_cmd->add_option("--host", up.host,
                     "run across hosts: start only the processes of this host (a name of the "
                     "scenario's hosts:) and join the other hosts' uvms-compose in one run");
  std::string vfile;
  std::vector<std::string> vsets;
  auto* val_cmd = app.add_subcommand("validate", "check SCENARIO without running it");
  val_cmd->add_option("scenario", vfile, "scenario YAML file")->required();
  val_cmd->add_option("--set", vsets, "override a scenario key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  auto* def_cmd = app.add_subcommand("defaults", "print every scenario key with unit, default, range");
  SecurityInitOptions sec;
  auto* sec_cmd = app.add_subcommand("security", "DDS Security files (dds.security: on)");
  sec_cmd->require_subcommand(1);
  auto* sec_init = sec_cmd->add_subcommand(
      "init", "make DIR: a CA, an identity and signed permissions per participant, and the "
              "signed governance (openssl)");
  sec_init->add_option("dir", sec.dir, "the folder to make (an existing CA in it is reused)")->required();
  sec_init->add_option("--scenario", sec.scenario,
                       "the graph whose participants get identities (default: the shipped "
                       "nodes, up to 8 optimiser instances)");
  sec_init->add_option("--set", sec.sets, "override a scenario key (repeatable)")->allow_extra_args(false);
  sec_init->add_option("--identity", sec.identities,
                       "an extra identity NAME:PUBLISH,..:SUBSCRIBE,.. (topics comma-separated)")
      ->allow_extra_args(false);
  uvms::compose::StudyOptions study;
  auto* study_cmd = app.add_subcommand(
      "study", "run a study (deploy/studies/*.yaml): every member over its seeds, then the overlay "
               "figures and DIR/results.md");
  study_cmd->add_option("file", study.file, "study YAML file")->required();
  study_cmd->add_option("--out", study.out, "study folder (default runs/NAME-TIMESTAMP)");
  study_cmd->add_option("--set", study.sets, "override a scenario key of every member (repeatable)")
      ->allow_extra_args(false);
  study_cmd->add_option("--members", study.members, "run only these members (comma-separated)")
      ->delimiter(',');
  study_cmd->add_option("--seeds", study.seeds, "seeds per member instead of the study's")
      ->check(CLI::Range(1, 100));
  study_cmd->add_option("--domain", study.domain, "DDS domain of the runs")->check(CLI::Range(0, 232));
  study_cmd->add_flag("--resume", study.resume, "keep the runs of --out that completed before");
  study_cmd->add_flag("--quiet", study.quiet, "no progress line in the runs");
  CLI11_PARSE(app, argc, argv);
  try {
    if (def_cmd->parsed()) {
      uc::print_defaults(std::cout);
      return kExitOk;
    }
    if (val_cmd->parsed()) return cmd_validate(vfile, vsets);
    if (sec_init->parsed()) return cmd_security_init(sec);
    if (study_cmd->parsed()) {
      return uvms::compose::run_study(
          study,
          [](const std::string& scenario, const std::vector<std::string>& sets, const std::string& out,
             std::optional<int> domain, bool quiet) {
            UpOptions o;
            o.scenario = scenario;
            o.sets = sets;
            o.out = out;
            o.domain = domain;
            o.quiet = quiet;
            return cmd_up(o);
          },
          scenario_problems);
    }
    return cmd_up(up);
  } catch (const uc::ConfigError& e) {
    std::fprintf(stderr, "uvms-compose: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-compose: %s\n", e.what());
    return kExitFailed;
  }
}

#include "node/node.hpp"

#include "node/peer_liveness.hpp"

#include <malloc.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <thread>

#include "config/loader.hpp"
#include "config/metrics.hpp"
#include "dds/signals.hpp"

namespace uvms::node {

using dds::Participant;
using dds::ShutdownSignals;
using dds::Vendor;

namespace {
Vendor to_vendor(config::DdsVendor v) {
  return v == config::DdsVendor::kCyclonedds ? Vendor::kCyclonedds : Vendor::kFastdds;
}

// The policy this process runs on; fifo and rr lock their memory now and later.
nlohmann::json lock_memory_if_realtime(const std::string& prog) {
  const int policy = ::sched_getscheduler(0);
  sched_param sp{};
  ::sched_getparam(0, &sp);
  const char* name = policy == SCHED_FIFO    ? "fifo"
                     : policy == SCHED_RR    ? "rr"
                     : policy == SCHED_BATCH ? "batch"
                     : policy == SCHED_IDLE  ? "idle"
                                             : "other";
  nlohmann::json j = {{"policy", name}, {"priority", sp.sched_priority},
                      {"nice", ::getpriority(PRIO_PROCESS, 0)}, {"mlockall", false}};
  if (policy == SCHED_FIFO || policy == SCHED_RR) {
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      j["mlockall"] = true;
    } else {
      std::fprintf(stderr, "%s: warning: mlockall refused (%s); running with pageable memory\n",
                   prog.c_str(), std::strerror(errno));
    }
  }
  return j;
}
}  // namespace

// glibc's threshold for serving an allocation with its own mmap starts at 128 KiB and rises to
// the largest such block freed. Cyclone's receive threads take 1 MiB buffers in turn and free
// each once its last message is delivered: after the first, the buffers came from the heap,
// where a locked process keeps every page it ever touched and an unlocked one every page
// below the heap's top, and a buffer that could not take the previous one's place added
// 1 MiB for good (bench/soak.sh: +1 MiB in every real-time node at about 65 s, the recorder
// +2 MiB through minute 2). A fixed threshold keeps blocks of 256 KiB and more in their own
// mappings, returned when freed; a fixed trim threshold of 4 MiB (about what the rise gave)
// keeps the heap from shrinking and growing by turns.
void fix_allocator_thresholds() {
  ::mallopt(M_MMAP_THRESHOLD, 256 * 1024);
  ::mallopt(M_TRIM_THRESHOLD, 4 * 1024 * 1024);
}

RateLoopOptions loop_options(const config::Scenario& s, double phase_us) {
  RateLoopOptions o;
  o.period = std::chrono::nanoseconds(std::llround(s.plant.dt_s * 1e9));
  o.phase = std::chrono::nanoseconds(std::llround(phase_us * 1e3));
  o.epoch_ns = epoch_from_environment();
  o.input_wait = std::chrono::nanoseconds(std::llround(s.realtime.input_wait_us * 1e3));
  return o;
}

dds::EndpointOptions stream_deadline(const config::Scenario& s) {
  dds::EndpointOptions o;
  if (s.clock == config::Clock::kRealtime && s.realtime.deadline_periods > 0) {
    o.deadline = std::chrono::nanoseconds(
        std::llround(s.realtime.deadline_periods * s.plant.dt_s * 1e9));
  }
  return o;
}

nlohmann::json loop_metrics(const RateLoopStats& stats) {
  return {{"ticks", stats.ticks},
          {"late_wakeups", stats.late_wakeups},
          {"overruns", stats.overruns},
          {"skipped_ticks", stats.skipped_ticks},
          {"max_wake_us", static_cast<double>(stats.max_wake_ns) * 1e-3}};
}

NodeRuntime::NodeRuntime(const config::NodeArgs& args, config::Scenario scenario,
                         std::string role)
    : args_(args), scenario_(std::move(scenario)) {
  const char* run = std::getenv("UVMS_RUN_ID");
  Identity self{run != nullptr ? run : "", std::move(role)};
  domain_ = config::resolve_domain(args_.domain, scenario_);
  Participant::Options o;
  o.domain = domain_;
  o.vendor = to_vendor(scenario_.dds.vendor);
  o.profile = scenario_.dds.participant_profile;
  o.name = args_.name;
  o.user_data = to_user_data(self);
  if (scenario_.dds.security == config::Security::kOn) {
    o.security_dir = std::filesystem::absolute(scenario_.dds.security_dir);
    o.security_identity = args_.name;  // the process's name: plant, optimizer-1, ...
  }
  o.profiles_file = config::resolve_data_path(scenario_, scenario_.dds.profiles_file);
  if (o.vendor == Vendor::kCyclonedds) {
    o.cyclone_config_file = config::resolve_cyclone_config(scenario_);
  }
  o.network = network_options(scenario_);
  participant_ = std::make_unique<Participant>(o);
  health_ = std::make_unique<HealthPublisher>(*participant_, scenario_.vehicle, args_.name,
                                              health_period(scenario_.dds.liveness_timeout_s));
  intake_ = std::make_unique<Intake>(*participant_, std::move(self), sample_limits(scenario_));
}

NodeRuntime::~NodeRuntime() {
  health_.reset();  // publishes NODE_STOPPING
  intake_.reset();
  participant_.reset();
}

void NodeRuntime::request_stop() {
  {
    std::lock_guard lk(stop_m_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  participant_->shutdown();
}

void NodeRuntime::results_ready(int rc) {
  if (results_done_) return;
  results_done_ = true;
  if (on_results_) on_results_(rc);
}

bool NodeRuntime::wait_for_stop(std::chrono::nanoseconds timeout) {
  std::unique_lock lk(stop_m_);
  stop_cv_.wait_for(lk, timeout, [&] { return stop_.load(); });
  return stop_;
}

int run_node(int argc, char** argv, const NodeDescription& d,
             const std::function<int(NodeRuntime&)>& body) {
  ShutdownSignals::block();  // before any thread exists
  const std::string prog = "uvms-" + d.name;
  CLI::App app{d.about, prog};
  config::NodeArgs args;
  config::add_node_options(app, args, d.name);
  if (d.add_options) d.add_options(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  const auto t0 = std::chrono::steady_clock::now();
  fix_allocator_thresholds();  // before the DDS threads allocate
  const nlohmann::json sched = lock_memory_if_realtime(prog);
  nlohmann::json metrics = nlohmann::json::object();
  int rc = 0;
  std::string error;
  bool written = false;
  // The run's figures go to --metrics before the DDS entities are torn down.
  auto write_metrics = [&] {
    written = true;
    if (!error.empty()) {
      std::fprintf(stderr, "%s: %s\n", prog.c_str(), error.c_str());
      metrics["error"] = error;
    }
    metrics["node"] = args.name;
    metrics["exit_code"] = rc;
    metrics["wall_s"] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (args.metrics) {
      try {
        config::write_json_atomically(*args.metrics, metrics);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", prog.c_str(), e.what());
        if (rc == 0) rc = 1;
      }
    }
  };
  try {
    std::unique_ptr<NodeRuntime> rt;
    try {
      rt = std::make_unique<NodeRuntime>(args, config::load_scenario(args.scenario, args.sets),
                                         d.name);
    } catch (const config::ConfigError& e) {
      std::fprintf(stderr, "%s: %s\n", prog.c_str(), e.what());
      return 2;
    }
    rt->metrics()["sched"] = sched;
    ShutdownSignals signals([&](int) { rt->request_stop(); });
    const auto exit_code = std::make_shared<std::atomic<int>>(0);  // outlives this frame
    // The teardown watchdog: everything is delivered and written by now; exit with the run's
    // code if the DDS teardown blocks (see NodeRuntime::results_ready).
    rt->on_results_ = [&](int code) {
      rc = code;
      metrics = rt->metrics();
      metrics["rejected"] = rt->intake().metrics();
      metrics["stopped_by_signal"] = signals.requested();
      write_metrics();
      exit_code->store(rc);
      std::thread([exit_code, name = prog] {
        std::this_thread::sleep_for(std::chrono::seconds(2));
        std::fprintf(stderr, "%s: DDS teardown did not finish within 2 s; exiting without it\n",
                     name.c_str());
        std::fflush(stderr);
        std::_Exit(exit_code->load());
      }).detach();
    };
    // Started by uvms-compose (it sets UVMS_RUN_DIR): let compose's health reader match first,
    // so it hears this node's states even if the run moves on at once (the last node started).
    if (std::getenv("UVMS_RUN_DIR") != nullptr) {
      rt->health().wait_for_readers(
          1, std::chrono::duration_cast<std::chrono::nanoseconds>(
                 std::chrono::duration<double>(rt->scenario().dds.discovery_timeout_s)));
    }
    int body_rc = 0;
    try {
      body_rc = body(*rt);
    } catch (const std::exception& e) {
      error = e.what();
      body_rc = 1;
    }
    if (!error.empty() && rt->results_done_) {
      rc = body_rc;
      exit_code->store(rc);
      write_metrics();  // the error after results_ready: say so in the file too
    }
    rt->results_ready(body_rc);
    rc = body_rc;
  } catch (const std::exception& e) {  // participant/health creation
    error = e.what();
    rc = 1;
  }
  if (!written) write_metrics();
  return rc;
}

dds::Network network_options(const config::Scenario& s) {
  const config::NetworkPlan plan = config::network_plan(s);
  dds::Network n;
  n.interfaces = plan.interfaces;
  n.peers = plan.peers;
  n.participants = plan.participants;
  n.discovery = plan.server ? dds::Discovery::kServer : dds::Discovery::kPeers;
  n.server_address = plan.server_address;
  n.server_port = plan.server_port;
  return n;
}

}  // namespace uvms::node

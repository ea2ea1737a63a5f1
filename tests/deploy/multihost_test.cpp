// One run across hosts (DESIGN.md section 10.6): the test makes two network namespaces joined
// by a veth pair (deploy/netns.sh), host `sim` (recorder, plant) and host `ctl` (observer,
// controller, optimiser), and runs `uvms-compose up --host NAME` in each. The lockstep figures
// must be those of the same run on one host, to the bit, and both runs recorded completely.
// Needs root and network namespaces; skipped (with the reason) where they are missing.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "config/metrics.hpp"
#include "tests/support/compose_args.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace ut = uvms::testing;

namespace {

int shell(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

// Two namespaces for one test, named and addressed after its DDS domain (unique while leased).
class Hosts {
 public:
  explicit Hosts(int domain)
      : a_("uvt" + std::to_string(domain) + "s"),
        b_("uvt" + std::to_string(domain) + "c"),
        net_("10.231." + std::to_string(domain) + ".") {
    if (geteuid() != 0) {
      why_ = "needs root (network namespaces)";
      return;
    }
    const std::string script = (ut::source_dir() / "deploy/netns.sh").string();
    if (shell("bash -c 'source " + script + " && uvms_netns_up " + a_ + " " + net_ + "1 " + b_ +
              " " + net_ + "2' >/dev/null 2>&1") != 0) {
      why_ = "cannot make network namespaces here (ip netns add failed)";
      return;
    }
    up_ = true;
  }
  ~Hosts() {
    if (up_) {
      shell("bash -c 'source " + (ut::source_dir() / "deploy/netns.sh").string() +
            " && uvms_netns_down " + a_ + " " + b_ + "' >/dev/null 2>&1");
    }
  }
  const std::string& skip_reason() const { return why_; }
  const std::string& sim() const { return a_; }
  const std::string& ctl() const { return b_; }
  std::string hosts_set() const {
    return "hosts=[{name: sim, address: " + net_ + "1}, {name: ctl, address: " + net_ + "2}]";
  }

 private:
  std::string a_, b_, net_, why_;
  bool up_ = false;
};

std::vector<std::string> compose_up(const fs::path& out, int domain,
                                    const std::vector<std::string>& sets) {
  return ut::grasp_up_args(out, domain, 200, sets);
}

std::vector<std::string> in_namespace(const std::string& ns, std::vector<std::string> argv) {
  // `ip netns exec` execs the command: the child is uvms-compose itself, in the namespace.
  argv.insert(argv.begin(), {fs::exists("/usr/sbin/ip") ? "/usr/sbin/ip" : "/sbin/ip", "netns",
                             "exec", ns});
  return argv;
}

int exit_of(std::optional<int> st) {
  return st && WIFEXITED(*st) ? WEXITSTATUS(*st) : -1;
}

// The simulated figures of summary.json (deploy/compare_runs.py's list).
const char* const kSimulated[] = {
    "sim_duration_s",  "steps",           "ee_error_rms_m",        "ee_error_final_m",
    "ee_error_max_m",  "tau_max_abs",     "tau_limit_violations",  "saturated_steps",
    "hinf_torque_share", "degraded_steps", "gains_updates",        "optimizer_evals",
    "optimizer_solves", "estimate_error_rms"};

struct Split {
  int sim_exit = -1, ctl_exit = -1;
  nlohmann::json sim, ctl;
};

// grasp.yaml split across the two hosts; `interrupt_ctl_after`: Ctrl-C to host ctl's
// uvms-compose that long after the start (0: none).
Split run_split(const Hosts& h, int domain, const fs::path& dir, std::vector<std::string> sets,
                std::chrono::milliseconds interrupt_ctl_after = 0ms) {
  sets.push_back(h.hosts_set());
  for (int i = 0; i < 5; ++i) {  // recorder, plant | observer, controller, optimizer
    sets.push_back("processes." + std::to_string(i) + ".host=" + (i < 2 ? "sim" : "ctl"));
  }
  auto ctl = compose_up(dir / "ctl", domain, sets);
  ctl.insert(ctl.end(), {"--host", "ctl"});
  auto sim = compose_up(dir / "sim", domain, sets);
  sim.insert(sim.end(), {"--host", "sim"});
  ut::ChildProcess c(in_namespace(h.ctl(), ctl), dir / "ctl.log");
  ut::ChildProcess s(in_namespace(h.sim(), sim), dir / "sim.log");
  if (interrupt_ctl_after > 0ms) {
    std::this_thread::sleep_for(interrupt_ctl_after);
    c.signal(SIGINT);
  }
  Split r;
  r.sim_exit = exit_of(s.wait(240s));
  r.ctl_exit = exit_of(c.wait(60s));
  if (fs::exists(dir / "sim/summary.json")) r.sim = uvms::config::read_json_file(dir / "sim/summary.json");
  if (fs::exists(dir / "ctl/summary.json")) r.ctl = uvms::config::read_json_file(dir / "ctl/summary.json");
  return r;
}

void expect_bit_identical(const std::vector<std::string>& sets, const std::string& tag) {
  ut::DomainLease lease;
  Hosts h(lease.domain());
  if (!h.skip_reason().empty()) GTEST_SKIP() << h.skip_reason();
  const fs::path dir = ut::fresh_dir(tag);
  std::vector<std::string> common{"duration_s=4", "recorder.plots=false",
                                  "dds.vendor=" + ut::test_vendor_name()};
  common.insert(common.end(), sets.begin(), sets.end());

  ut::ChildProcess one(compose_up(dir / "one", lease.domain(), common), dir / "one.log");
  ASSERT_EQ(exit_of(one.wait(240s)), 0) << ut::read_file(dir / "one.log");
  const auto base = uvms::config::read_json_file(dir / "one/summary.json");

  const Split r = run_split(h, lease.domain(), dir, common);
  ASSERT_EQ(r.sim_exit, 0) << ut::read_file(dir / "sim.log");
  ASSERT_EQ(r.ctl_exit, 0) << ut::read_file(dir / "ctl.log");
  // The recorder's host holds the run: every process of both hosts, with its metrics.
  for (const char* p : {"recorder", "plant", "observer", "controller", "optimizer"}) {
    ASSERT_TRUE(r.sim["processes"].contains(p)) << r.sim["processes"].dump();
    EXPECT_EQ(r.sim["processes"][p]["exit_code"], 0) << p;
    EXPECT_FALSE(r.sim["processes"][p].contains("metrics")) << p << ": " << r.sim["processes"][p];
  }
  EXPECT_EQ(r.sim["hosts"]["ctl"]["processes"].size(), 3u) << r.sim["hosts"].dump();
  EXPECT_EQ(r.ctl["merged_into"], "sim");
  EXPECT_EQ(r.sim["run_id"], r.ctl["run_id"]);  // one run, without --run-id
  EXPECT_TRUE(r.sim["deterministic"].get<bool>());
  EXPECT_TRUE(base["recording_check"]["ok"].get<bool>()) << base["recording_check"];
  // Every writer's count, from both hosts' nodes, against the one recording.
  EXPECT_TRUE(r.sim["recording_check"]["ok"].get<bool>()) << r.sim["recording_check"];
  for (const char* k : kSimulated) EXPECT_EQ(r.sim[k], base[k]) << k;
  EXPECT_GT(r.sim["gains_updates"].get<int>(), 0);  // the optimiser's gains crossed hosts
}

}  // namespace

TEST(MultiHost, LockstepSplitAcrossTwoHostsIsBitIdenticalToOneHostAndRecordedCompletely) {
  expect_bit_identical({}, "multihost_peers");
}

TEST(MultiHost, WithTheDiscoveryServerTheSplitRunIsBitIdenticalToo) {
  if (ut::test_vendor_name() != "fastdds") {
    GTEST_SKIP() << "dds.discovery: server is Fast DDS only (the fastdds. run of this test)";
  }
  expect_bit_identical({"dds.discovery=server"}, "multihost_server");
}

// Ctrl-C on host ctl: its processes stop and report; host sim ends the run (peer_stopped),
// and what was recorded up to then is kept.
TEST(MultiHost, CtrlCOnOneHostEndsTheRunOnTheOther) {
  ut::DomainLease lease;
  Hosts h(lease.domain());
  if (!h.skip_reason().empty()) GTEST_SKIP() << h.skip_reason();
  const fs::path dir = ut::fresh_dir("multihost_sigint");
  const Split r = run_split(h, lease.domain(), dir,
                            {"duration_s=60", "recorder.plots=false",
                             "dds.vendor=" + ut::test_vendor_name()},
                            8s);
  EXPECT_EQ(r.ctl_exit, 130) << ut::read_file(dir / "ctl.log");
  EXPECT_EQ(r.ctl["outcome"], "sigint");
  EXPECT_EQ(r.sim_exit, 1) << ut::read_file(dir / "sim.log");
  EXPECT_EQ(r.sim["outcome"], "peer_stopped") << ut::read_file(dir / "sim.log");
  EXPECT_LT(r.sim["wall_s"].get<double>(), 40.0);  // not the 60 s of simulated time
  EXPECT_TRUE(fs::exists(dir / "sim/run.db"));
  EXPECT_GT(r.sim["recorder"]["rows"].get<int>(), 0);
}

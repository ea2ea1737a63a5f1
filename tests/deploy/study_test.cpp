// `uvms-compose study` as a user runs it: a small study of real runs over DDS (two laws, two
// seeds, 1.5 s each) and a small Case 2 comparison; the tables must be the statistics of the
// runs' own summaries, and bad input must stop the study before any run.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace ut = uvms::testing;
using Json = nlohmann::json;

namespace {

Json read_json(const fs::path& f) { return Json::parse(ut::read_file(f)); }

int run(const std::vector<std::string>& args, const fs::path& log,
        std::chrono::seconds timeout = 400s) {
  std::vector<std::string> argv{(ut::bin_dir() / "uvms-compose").string(), "study"};
  argv.insert(argv.end(), args.begin(), args.end());
  ut::ChildProcess c(argv, log);
  const auto status = c.wait(timeout);
  if (!status) return -1;
  return WIFEXITED(*status) ? WEXITSTATUS(*status) : -1;
}

fs::path write_study(const fs::path& dir, const std::string& body) {
  const fs::path f = dir / "study.yaml";
  std::ofstream(f) << "scenario: " << (ut::source_dir() / "deploy/scenarios/grasp.yaml").string()
                   << "\n"
                   << body;
  return f;
}

std::vector<std::string> common_sets(int domain) {
  return {"--domain",
          std::to_string(domain),
          "--quiet",
          "--set",
          "duration_s=1.5",
          "--set",
          "dds.profiles_file=" + ut::profiles_file().string()};
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double sample_sd(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

TEST(Study, RunsEveryMemberOverItsSeedsAndTabulatesTheirSummaries) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("study-runs");
  const auto file = write_study(dir, R"(name: mini
kind: runs
seeds: 2
detail_member: proposed
members:
  - name: proposed
    set: [controller.law=proposed]
  - name: ctc
    set: [controller.law=ctc, optimizer.instances=0]
)");
  std::vector<std::string> args{file.string(), "--out", (dir / "out").string()};
  for (const auto& a : common_sets(lease.domain())) args.push_back(a);
  ASSERT_EQ(run(args, dir / "study.log"), 0) << ut::read_file(dir / "study.log");

  const Json study = read_json(dir / "out/study.json");
  EXPECT_EQ(study["state"], "done");
  const Json results = read_json(dir / "out/results.json");
  ASSERT_EQ(results["members"].size(), 2u);
  for (const auto& row : results["members"]) {
    const std::string name = row["name"];
    SCOPED_TRACE(name);
    ASSERT_EQ(row["runs"], 2);
    // The table's figures are the mean and sample sd of the runs' own summary.json values.
    std::vector<double> rms, peak_joint;
    std::set<std::string> factors;
    for (int seed : {1, 2}) {
      const fs::path run_dir = dir / "out" / name / ("seed-" + std::to_string(seed));
      const Json s = read_json(run_dir / "summary.json");
      EXPECT_EQ(s["outcome"], "completed");
      EXPECT_EQ(s["seed"], seed);
      EXPECT_EQ(s["law"], name);
      rms.push_back(s["ee_error_rms_m"].get<double>());
      double pj = 0;
      for (int i = 6; i < 12; ++i) pj = std::max(pj, std::abs(s["tau_max_abs"][i].get<double>()));
      peak_joint.push_back(pj);
      EXPECT_FALSE(fs::exists(run_dir / "plots/csv"))
          << "the CSV export is removed (run.db keeps it)";
      EXPECT_TRUE(fs::exists(run_dir / "run.db"));
      EXPECT_TRUE(fs::exists(run_dir / "plots/ee_error.png"));
      // The seed draws the model-uncertainty signs: each seed's resolved scenario has its own.
      const std::string resolved = ut::read_file(run_dir / "scenario.resolved.yaml");
      factors.insert(resolved.substr(resolved.find("factors:"), 400));
    }
    EXPECT_EQ(factors.size(), 2u) << "seeds 1 and 2 drew the same uncertainty factors";
    EXPECT_NEAR(row["ee_error_rms_m"]["mean"].get<double>(), mean(rms), 1e-15);
    EXPECT_NEAR(row["ee_error_rms_m"]["sd"].get<double>(), sample_sd(rms), 1e-15);
    EXPECT_EQ(row["ee_error_rms_m"]["min"].get<double>(), std::min(rms[0], rms[1]));
    EXPECT_NEAR(row["groups"][2]["max_abs"]["mean"].get<double>(), mean(peak_joint), 1e-12);
    EXPECT_EQ(row["groups"][2]["limit"].get<double>(), 500.0);  // eq. 39, joints
  }
  // The proposed runs have the optimiser's figures, the fixed-gains ctc runs none.
  EXPECT_TRUE(results["members"][0]["optimizer_solve_ms_p50"].is_object());
  EXPECT_TRUE(results["members"][1]["optimizer_solve_ms_p50"].is_null());

  // Overlay figure: every member and seed in its data; Figs. 12-14 of the detail member.
  const std::string csv = ut::read_file(dir / "out/figures/ee_error.csv");
  for (const std::string key : {"\nproposed,1,", "\nproposed,2,", "\nctc,1,", "\nctc,2,"}) {
    EXPECT_NE(csv.find(key), std::string::npos) << key;
  }
  EXPECT_TRUE(fs::exists(dir / "out/figures/ee_path_3d.png"));
  EXPECT_TRUE(fs::exists(dir / "out/figures/fig14_joint_torques.png"));
  const std::string md = ut::read_file(dir / "out/results.md");
  EXPECT_NE(md.find("| proposed | 2/2 |"), std::string::npos) << md;

  // --resume keeps completed runs (their summaries are not rewritten).
  const auto before = fs::last_write_time(dir / "out/ctc/seed-2/summary.json");
  args.push_back("--resume");
  ASSERT_EQ(run(args, dir / "resume.log"), 0) << ut::read_file(dir / "resume.log");
  EXPECT_EQ(fs::last_write_time(dir / "out/ctc/seed-2/summary.json"), before);
  EXPECT_NE(ut::read_file(dir / "resume.log").find("kept (completed before)"), std::string::npos);
}

TEST(Study, BadInputStopsBeforeAnyRun) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("study-bad");
  const auto file = write_study(dir, R"(name: bad
members:
  - name: a
    set: [controller.law=proposed]
  - name: b
    set: [controller.lw=pid]
)");
  std::vector<std::string> args{file.string(), "--out", (dir / "out").string()};
  for (const auto& a : common_sets(lease.domain())) args.push_back(a);
  EXPECT_EQ(run(args, dir / "bad.log", 60s), 2);
  const std::string log = ut::read_file(dir / "bad.log");
  EXPECT_NE(log.find("member b: --set controller.lw=pid"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir / "out")) << "nothing may run before every member is valid";

  args[0] = write_study(dir, "name: ok\nmembers:\n  - name: a\n").string();
  args.push_back("--members");
  args.push_back("a,zz");
  EXPECT_EQ(run(args, dir / "members.log", 60s), 2);
  EXPECT_NE(ut::read_file(dir / "members.log").find("'zz' is not a member of ok (a)"),
            std::string::npos)
      << ut::read_file(dir / "members.log");
}

// Ctrl-C stops the study after the run in progress, keeps every finished run, reports them
// and exits 130.
TEST(Study, SigintStopsTheStudyAndReportsWhatCompleted) {
  ut::DomainLease lease;
  const auto dir = ut::fresh_dir("study-sigint");
  const auto file = write_study(dir, R"(name: stop
seeds: 3
members:
  - name: ctc
    set: [controller.law=ctc, optimizer.instances=0]
)");
  std::vector<std::string> argv{(ut::bin_dir() / "uvms-compose").string(), "study", file.string(),
                                "--out", (dir / "out").string()};
  for (const auto& a : common_sets(lease.domain())) argv.push_back(a);
  ut::ChildProcess c(argv, dir / "study.log");
  // Interrupt once the second run has started.
  const auto deadline = std::chrono::steady_clock::now() + 120s;
  while (!fs::exists(dir / "out/ctc/seed-2/scenario.resolved.yaml") &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(fs::exists(dir / "out/ctc/seed-2/scenario.resolved.yaml"))
      << ut::read_file(dir / "study.log");
  c.signal(SIGINT);
  const auto status = c.wait(60s);
  ASSERT_TRUE(status.has_value()) << "uvms-compose study did not stop";
  EXPECT_EQ(WIFEXITED(*status) ? WEXITSTATUS(*status) : -1, 130)
      << ut::read_file(dir / "study.log");
  const Json study = read_json(dir / "out/study.json");
  EXPECT_EQ(study["state"], "interrupted");
  EXPECT_EQ(study["members"][0]["runs"].size(), 2u);  // seed 3 never started
  EXPECT_FALSE(fs::exists(dir / "out/ctc/seed-3"));
  const Json results = read_json(dir / "out/results.json");
  EXPECT_EQ(results["members"][0]["runs"], 1);  // seed 1 completed, seed 2 interrupted
  EXPECT_EQ(read_json(dir / "out/ctc/seed-1/summary.json")["outcome"], "completed");
  EXPECT_TRUE(ut::processes_matching((dir / "out").string()).empty())
      << "a child outlived the study";
}

TEST(Study, CompareTabulatesEveryOptimiserAgainstReference) {
  const auto dir = ut::fresh_dir("study-compare");
  const auto file = write_study(dir, R"(name: mini2
kind: compare
seeds: 2
set: [duration_s=1, optimizer.compare.max_evals=300, optimizer.compare.reference_starts=1,
      optimizer.compare.reference_start_evals=300]
members:
  - name: wolf_pack
  - name: kleinman
)");
  ASSERT_EQ(run({file.string(), "--out", (dir / "out").string()}, dir / "compare.log"), 0)
      << ut::read_file(dir / "compare.log");
  const Json results = read_json(dir / "out/results.json");
  std::map<std::string, Json> rows;
  for (const auto& r : results["members"]) rows[r["name"]] = r;
  ASSERT_EQ(rows.size(), 3u) << results.dump();  // + reference, always run
  for (const auto& [name, r] : rows) {
    SCOPED_TRACE(name);
    EXPECT_EQ(r["repeats"], 2);
    EXPECT_GT(r["ms_median"].get<double>(), 0.0);
    EXPECT_GT(r["gamma_ratio_best"].get<double>(), 0.0);
  }
  // reference is the yardstick: its best solve defines gamma_ref, so its best ratio is exactly 1.
  EXPECT_EQ(rows["reference"]["gamma_ratio_best"].get<double>(), 1.0);
  EXPECT_LE(rows["kleinman"]["evals_median"].get<double>(), 300.0);
  EXPECT_TRUE(fs::exists(dir / "out/figures/fig8_compare.png"));
  EXPECT_NE(ut::read_file(dir / "out/results.md").find("| kleinman | 2 |"), std::string::npos)
      << ut::read_file(dir / "out/results.md");
}

}  // namespace

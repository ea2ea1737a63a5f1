// `uvms-optimizer compare` and its snapshot I/O (optimizer/compare.hpp) on the grasp scenario.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include <nlohmann/json.hpp>

#include "config/loader.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "optimizer/compare.hpp"
#include "optimizer/solver.hpp"
#include "sim/simulation.hpp"
#include "tests/support/test_support.hpp"

namespace {

using uvms::opt::Snapshot;

std::filesystem::path grasp_file() {
  return uvms::testing::source_dir() / "deploy/scenarios/grasp.yaml";
}

uvms::config::Scenario grasp(const std::vector<std::string>& sets = {}) {
  return uvms::config::load_scenario(grasp_file(), sets);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same_bits(const uvms::model::Vec12& a, const uvms::model::Vec12& b) {
  for (int i = 0; i < 12; ++i) {
    if (!same_bits(a(i), b(i))) return false;
  }
  return true;
}

nlohmann::json load_json(const std::filesystem::path& f) {
  std::ifstream in(f);
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(CompareSnapshots, JsonRoundTripsBitExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Snapshot> in(3);
  for (std::size_t n = 0; n < in.size(); ++n) {
    Snapshot& s = in[n];
    s.state_seq = 1234567890123ull + n;
    s.t_ns = -5 + static_cast<std::int64_t>(n) * 1000000007;
    for (auto* v : {&s.q, &s.dq, &s.q_d, &s.dq_d, &s.ddq_d, &s.tau_c}) {
      // Awkward doubles: long mantissas, tiny and huge exponents, subnormals, -0.
      for (int i = 0; i < 12; ++i) (*v)(i) = u(rng) * std::pow(10.0, 40.0 * u(rng));
    }
    s.law = static_cast<uvms::config::ControlLaw>(n);
  }
  in[0].q(0) = -0.0;
  in[0].q(1) = 4.9e-324;
  in[0].q(2) = 0.1;
  in[0].q(3) = 1.0 / 3.0;
  in[0].q(4) = std::numeric_limits<double>::max();
  const auto file = uvms::testing::fresh_dir("compare-snap") / "snapshots.json";
  uvms::opt::write_snapshots(file, in);
  const auto out = uvms::opt::read_snapshots(file);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t n = 0; n < in.size(); ++n) {
    EXPECT_EQ(out[n].state_seq, in[n].state_seq);
    EXPECT_EQ(out[n].t_ns, in[n].t_ns);
    EXPECT_EQ(out[n].law, in[n].law);
    EXPECT_TRUE(same_bits(out[n].q, in[n].q)) << n;
    EXPECT_TRUE(same_bits(out[n].dq, in[n].dq)) << n;
    EXPECT_TRUE(same_bits(out[n].q_d, in[n].q_d)) << n;
    EXPECT_TRUE(same_bits(out[n].dq_d, in[n].dq_d)) << n;
    EXPECT_TRUE(same_bits(out[n].ddq_d, in[n].ddq_d)) << n;
    EXPECT_TRUE(same_bits(out[n].tau_c, in[n].tau_c)) << n;
  }
}

TEST(CompareSnapshots, BadFilesGiveOneLineErrors) {
  const auto dir = uvms::testing::fresh_dir("compare-bad");
  EXPECT_THROW(uvms::opt::read_snapshots(dir / "missing.json"), std::runtime_error);
  {
    std::ofstream(dir / "garbage.json") << "{ not json";
  }
  try {
    uvms::opt::read_snapshots(dir / "garbage.json");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
  {
    std::ofstream(dir / "short.json")
        << R"({"format":"uvms-snapshots","version":1,"snapshots":[{"state_seq":1,"t_ns":0,)"
           R"("law":"proposed","q":[1,2],"dq":[],"q_d":[],"dq_d":[],"ddq_d":[],"tau_c":[]}]})";
  }
  try {
    uvms::opt::read_snapshots(dir / "short.json");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'q' must be a list of 12 numbers"), std::string::npos)
        << e.what();
  }
  std::vector<Snapshot> bad(1);
  bad[0].q(3) = std::nan("");
  EXPECT_THROW(uvms::opt::write_snapshots(dir / "nan.json", bad), std::runtime_error);
}

TEST(CompareSnapshots, CollectTakesPeriodicAndStepSnapshotsFromTheHarness) {
  // optimizer.instances = 0 here too: the harness below must run on the same (default) gains.
  const auto s = grasp({"duration_s=6", "optimizer.instances=0"});
  const auto snaps = uvms::opt::collect_snapshots(s);
  // t = 0, 2, 4 s, then just before (t < 5 s) and just after the 5 s step (the first state it
  // has acted on: sampled at k = 5000, seen in state 5001); the 10 and 15 s steps are past 6 s.
  const std::vector<std::uint64_t> want{0, 2000, 4000, 4999, 5001};
  ASSERT_EQ(snaps.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(snaps[i].state_seq, want[i]);
    EXPECT_EQ(snaps[i].t_ns, static_cast<std::int64_t>(want[i]) * 1000000);
    EXPECT_EQ(snaps[i].law, s.controller.law);
  }
  // Every field is the harness's own at that k.
  uvms::sim::Simulation sim(s);
  std::size_t next = 0;
  while (!sim.done() && next < want.size()) {
    const auto& v = sim.step();
    if (v.k != want[next]) continue;
    const Snapshot& sn = snaps[next];
    EXPECT_TRUE(same_bits(sn.q, v.state->q)) << v.k;
    EXPECT_TRUE(same_bits(sn.dq, v.state->dq)) << v.k;
    EXPECT_TRUE(same_bits(sn.q_d, v.reference->q_d)) << v.k;
    EXPECT_TRUE(same_bits(sn.dq_d, v.reference->dq_d)) << v.k;
    EXPECT_TRUE(same_bits(sn.ddq_d, v.reference->ddq_d)) << v.k;
    EXPECT_TRUE(same_bits(sn.tau_c, *v.estimate)) << v.k;
    ++next;
  }
  EXPECT_EQ(next, want.size());
  // Collection forces optimizer.instances = 0 (grasp runs one instance): the same snapshots.
  const auto with_optimizer = uvms::opt::collect_snapshots(grasp({"duration_s=6"}));
  ASSERT_EQ(with_optimizer.size(), snaps.size());
  EXPECT_TRUE(same_bits(with_optimizer.back().q, snaps.back().q));
  EXPECT_TRUE(same_bits(with_optimizer.back().tau_c, snaps.back().tau_c));
  // The disturbance shows between the two step snapshots: the estimate moves.
  EXPECT_GT((snaps[4].tau_c - snaps[3].tau_c).norm(), 0.0);
}

TEST(Compare, RatiosToReferenceAndBudgetHold) {
  const auto out = uvms::testing::fresh_dir("compare-run");
  uvms::opt::CompareArgs a;
  a.scenario = grasp_file();
  a.sets = {"duration_s=6", "optimizer.compare.snapshot_every_s=3"};
  a.out = out;
  a.algorithms = {"wolf_pack", "kleinman", "reference"};
  a.max_evals = 2000;
  a.quiet = true;
  ASSERT_EQ(uvms::opt::run_compare(a), 0);
  const auto j = load_json(out / "compare.json");
  EXPECT_EQ(j["budget"].get<std::uint64_t>(), 2000u);
  EXPECT_EQ(j["collection"]["optimizer_instances"].get<int>(), 0);
  // t = 0, 3 s and around the 5 s step.
  ASSERT_EQ(j["snapshots"].size(), 4u);
  const auto& recs = j["records"];
  ASSERT_EQ(recs.size(), 3u * 4u);
  for (const auto& r : recs) {
    const std::string who = r["algorithm"].get<std::string>() + " on snapshot " +
                            std::to_string(r["snapshot"].get<int>());
    ASSERT_TRUE(r["ratio"].is_number()) << who;
    // reference is the best of the same function: beating it is a finding, not noise.
    EXPECT_GE(r["ratio"].get<double>(), 1 - 1e-9) << who << " beat reference";
    EXPECT_LE(r["evals"].get<std::uint64_t>(), 2000u) << who;
    EXPECT_GT(r["evals"].get<std::uint64_t>(), 0u) << who;
    EXPECT_TRUE(r["feasible"].get<bool>()) << who;
    const auto& tr = r["trace"];
    ASSERT_FALSE(tr.empty()) << who;
    EXPECT_LE(tr.size(), 200u) << who;
    for (std::size_t k = 1; k < tr.size(); ++k) {
      EXPECT_LE(tr[k][1].get<double>(), tr[k - 1][1].get<double>()) << who;  // best only falls
      EXPECT_LE(tr[k][0].get<std::uint64_t>(), 2000u) << who;
    }
    if (r["algorithm"] == "reference") {
      EXPECT_TRUE(r["evals_to_2pct"].is_number()) << who;
    }
  }
  // The warm measurement across the 5 s step.
  ASSERT_TRUE(j["warm"].is_object());
  EXPECT_DOUBLE_EQ(j["warm"]["step_t_s"].get<double>(), 5.0);
  for (const auto& w : j["warm"]["runs"]) {
    EXPECT_GE(w["final_ratio"].get<double>(), 1 - 1e-9);
    EXPECT_LE(w["evals"].get<std::uint64_t>(), 2000u);
    // The warm start is among the starts: never worse than where it began.
    EXPECT_LE(w["cost"].get<double>(), w["initial_cost"].get<double>());
  }
  for (const char* k : {"wolf_pack", "kleinman", "reference"}) {
    ASSERT_TRUE(j["summary"].contains(k)) << k;
    EXPECT_DOUBLE_EQ(j["summary"][k]["feasible_fraction"].get<double>(), 1.0) << k;
  }
  EXPECT_NEAR(j["summary"]["reference"]["median_ratio"].get<double>(), 1.0, 1e-12);

  // The tool's timed solve is GainsSolver::solve: same cost from the saved snapshots, cold
  // (period = repeat 0) and warm across the step (period 0, then 1 with the same solver).
  const auto snaps = uvms::opt::read_snapshots(out / "snapshots.json");
  ASSERT_EQ(snaps.size(), 4u);
  const auto s = grasp(a.sets);
  const uvms::model::Model nominal(
      uvms::model::nominal_params(uvms::model::load_model_params(s), s));
  for (const auto& r : recs) {
    if (r["algorithm"] != "wolf_pack") continue;
    uvms::opt::GainsSolver g(nominal, s, 0, uvms::config::OptAlgorithm::kWolfPack);
    const auto sol = g.solve(snaps[r["snapshot"].get<std::size_t>()], 0, {}, 2000);
    EXPECT_EQ(sol.eval.cost, r["cost"].get<double>()) << r["snapshot"];
    EXPECT_EQ(sol.evals, r["evals"].get<std::uint64_t>()) << r["snapshot"];
  }
  {
    uvms::opt::GainsSolver g(nominal, s, 0, uvms::config::OptAlgorithm::kWolfPack);
    g.solve(snaps[j["warm"]["before_snapshot"].get<std::size_t>()], 0, {}, 2000);
    const auto sol = g.solve(snaps[j["warm"]["after_snapshot"].get<std::size_t>()], 1, {}, 2000);
    EXPECT_EQ(sol.eval.cost, j["warm"]["runs"][0]["cost"].get<double>());
  }
  EXPECT_TRUE(std::filesystem::exists(out / "snapshots.json"));
}

TEST(Compare, BadArgumentsThrowOneLineErrors) {
  uvms::opt::CompareArgs a;
  a.scenario = grasp_file();
  a.out = uvms::testing::fresh_dir("compare-args");
  a.algorithms = {"wolf_pack", "simplex"};
  try {
    uvms::opt::run_compare(a);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown algorithm 'simplex'"), std::string::npos);
  }
  a.algorithms = {};
  a.full_budget = true;
  a.max_evals = 10;
  EXPECT_THROW(uvms::opt::run_compare(a), std::invalid_argument);
  uvms::opt::SolveBenchArgs b;
  b.scenario = grasp_file();
  b.solves = 0;
  EXPECT_THROW(uvms::opt::run_solve_bench(b), std::invalid_argument);
}

TEST(SolveBench, WritesItsFigures) {
  const auto dir = uvms::testing::fresh_dir("solve-bench");
  const auto s = grasp({"duration_s=1"});
  uvms::opt::write_snapshots(dir / "snapshots.json", uvms::opt::collect_snapshots(s));
  uvms::opt::SolveBenchArgs b;
  b.scenario = grasp_file();
  b.snapshots = dir / "snapshots.json";
  b.solves = 3;
  b.max_evals = 500;
  b.out_json = dir / "bench.json";
  ASSERT_EQ(uvms::opt::run_solve_bench(b), 0);
  const auto j = load_json(b.out_json);
  EXPECT_EQ(j["solves"].get<int>(), 3);
  EXPECT_LE(j["evals"].get<std::uint64_t>(), 1500u);
  EXPECT_GT(j["solves_per_s"].get<double>(), 0.0);
  EXPECT_GE(j["nproc"].get<int>(), 1);
  EXPECT_GT(j["seconds"].get<double>(), 0.0);
}

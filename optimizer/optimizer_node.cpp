// uvms-optimizer: the online gains optimiser as a DDS node (DESIGN.md sections 3 and 7), and
// its offline tools.
//
//   uvms-optimizer [node options]            the node
//   uvms-optimizer compare --scenario F --out DIR   the paper's Case 2 (optimizer/compare.hpp)
//   uvms-optimizer solve-bench --snapshots F        solves per second on saved snapshots
//
//   reads  uvms/state, uvms/reference, uvms/estimate (every sample), uvms/gains (migration)
//   writes uvms/gains (keyed by vehicle and optimizer.instance), uvms/health
//
// lockstep: period n is solved on the snapshot of state n P (state, reference and estimate of
//   that step) with optimizer.max_evals evaluations, warm-started from this instance's last
//   solution; with k instances, instance j first waits (optimizer.timeout_s) for the others'
//   solutions of period n - 1 and puts them among its starts (migration). Deterministic:
//   the in-process harness does exactly the same (sim/simulation.cpp). After a restart it
//   solves the newest complete snapshot it sees (catching up), without waiting for migrants.
// realtime: solves continuously on the newest complete snapshot and publishes after each solve.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <map>
#include <optional>
#include <vector>

#include <CLI/CLI.hpp>

#include "config/loader.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "lockstep/gains.hpp"
#include "lockstep/snapshot.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "node/gains_message.hpp"
#include "node/node.hpp"
#include "optimizer/compare.hpp"
#include "optimizer/solver.hpp"

using namespace std::chrono_literals;
namespace ud = uvms::dds;
namespace un = uvms::node;
using uvms::dds::seconds;
using uvms::dds::vec12;
using uvms::model::Vec12;
using Clock = std::chrono::steady_clock;

namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

class OptimizerNode {
 public:
  explicit OptimizerNode(un::NodeRuntime& rt)
      : rt_(rt),
        s_(rt.scenario()),
        instance_(s_.optimizer.instance),
        instances_(uvms::lockstep::gains_instances(s_)),
        schedule_(uvms::lockstep::gains_schedule(s_)),
        lockstep_(s_.clock == uvms::config::Clock::kLockstep),
        book_(instances_),
        snapshots_(s_, schedule_, lockstep_) {
    if (instances_ > 0 && instance_ >= s_.optimizer.instances) {
      throw std::invalid_argument("optimizer.instance " + std::to_string(instance_) +
                                  " must be below optimizer.instances " +
                                  std::to_string(s_.optimizer.instances));
    }
  }

  int run() {
    if (instances_ == 0) {
      // Nothing to optimise: stay up (compose keeps the process list) but publish nothing.
      rt_.health().set_state(uvms::NODE_RUNNING,
                             std::string("idle: law ") +
                                 std::string(uvms::config::enum_name(s_.controller.law)) +
                                 (s_.optimizer.instances == 0 ? " with optimizer.instances 0"
                                                              : " takes no optimised gains"));
      while (!rt_.wait_for_stop(1s)) {
      }
      write_metrics();
      return 0;
    }
    truth_ = uvms::model::load_model_params(s_);
    nominal_.emplace(uvms::model::nominal_params(truth_, s_));
    solver_.emplace(*nominal_, s_, instance_);
    auto& p = rt_.participant();
    references_.emplace(p, ud::topics::kReference, ud::topics::kReference.reader_all_profile,
                        ud::EndpointOptions{}, rt_.intake().gate(ud::topics::kReference));
    estimates_.emplace(p, ud::topics::kEstimate, ud::topics::kEstimate.reader_all_profile,
                       ud::EndpointOptions{}, rt_.intake().gate(ud::topics::kEstimate));
    gains_in_.emplace(p, ud::topics::kGains, ud::topics::kGains.reader_all_profile,
                      ud::EndpointOptions{}, rt_.intake().gate(ud::topics::kGains));
    gains_out_.emplace(p, ud::topics::kGains);
    // Reference 0 and estimate 0 must not be lost (VOLATILE streams): our readers match their
    // writers before we subscribe to uvms/state, which the plant counts before it publishes
    // state 0; the controller and the observer wait for our readers on their side before
    // they write reference 0 and estimate 0.
    const auto discovery = seconds(s_.dds.discovery_timeout_s);
    references_->wait_for_writers(1, discovery);
    estimates_->wait_for_writers(1, discovery);
    states_.emplace(p, ud::topics::kState, ud::topics::kState.reader_all_profile,
                    ud::EndpointOptions{}, rt_.intake().gate(ud::topics::kState));
    msg_.vehicle(s_.vehicle);
    msg_.instance(static_cast<std::uint32_t>(instance_));
    msg_.algorithm(static_cast<uvms::Algorithm>(static_cast<int>(s_.optimizer.algorithm) + 1));
    rt_.health().set_state(uvms::NODE_RUNNING, "waiting for the first snapshot");

    while (!rt_.stop_requested()) {
      const auto w = states_->wait(50ms);
      if (w == ud::WaitResult::kShutdown) break;
      drain();
      if (auto snap = snapshots_.take()) solve(*snap);
    }
    gains_out_->wait_for_acknowledgments(1s);
    write_metrics();
    rt_.results_ready(0);  // before the endpoints are deleted
    return 0;
  }

 private:
  void drain() {
    states_->take_all([&](const uvms::State& m) {
      if (m.vehicle() == s_.vehicle) {
        snapshots_.add_state(m.seq(), m.t_ns(), vec12(m.q()), vec12(m.dq()));
      }
    });
    references_->take_all([&](const uvms::Reference& m) {
      if (m.vehicle() == s_.vehicle) {
        snapshots_.add_reference(m.state_seq(), vec12(m.q_d()), vec12(m.dq_d()), vec12(m.ddq_d()));
      }
    });
    estimates_->take_all([&](const uvms::Estimate& m) {
      if (m.vehicle() == s_.vehicle) snapshots_.add_estimate(m.state_seq(), vec12(m.tau_c()));
    });
    // Kept for lockstep migration only (realtime never migrates): the book grew by every
    // gains message of the run in realtime, 0.6 MB a minute (bench/soak.sh).
    gains_in_->take_all([&](const uvms::Gains& m) {
      if (migrates() && m.vehicle() == s_.vehicle) book_.add(un::from_message(m));
    });
  }

  bool migrates() const { return lockstep_ && instances_ >= 2; }

  // Lockstep migration: the other instances' solutions of period n - 1.
  std::vector<std::vector<double>> migrants(std::uint64_t n) {
    std::vector<std::vector<double>> out;
    if (!lockstep_ || instances_ < 2 || n == 0 || !solved_any_ || last_period_ + 1 != n) {
      return out;
    }
    const auto others = [&] { return uvms::lockstep::migrants_available(book_, n, instance_); };
    const auto deadline = Clock::now() + seconds(s_.optimizer.timeout_s);
    while (others() < instances_ - 1 && Clock::now() < deadline && !rt_.stop_requested()) {
      gains_in_->wait(50ms);
      gains_in_->take_all([&](const uvms::Gains& m) {
        if (m.vehicle() == s_.vehicle) book_.add(un::from_message(m));
      });
    }
    if (others() < instances_ - 1) ++late_migrations_;
    out = uvms::lockstep::migrants(book_, n, instance_, solver_->evaluator());
    migrations_ += out.size();
    return out;
  }

  void solve(const uvms::opt::Snapshot& snap) {
    if (!solved_any_) {
      // uvms/gains keeps one sample per instance for late joiners: the readers the plant waits
      // for (recorder, observer, controller, ...) and the other islands must be matched before
      // the first solution goes out, or they would see only the newest. At most 2 s: a state
      // reader that does not read gains (a test's) must not stall the run.
      // (+ 1: this process's own migration reader matches its writer too.)
      const auto want =
          uvms::config::state_readers_in_graph(s_) + static_cast<std::size_t>(instances_);
      gains_out_->wait_for_readers(
          want, std::min(seconds(s_.dds.discovery_timeout_s), std::chrono::nanoseconds(2s)));
    }
    const std::uint64_t n = lockstep_ ? schedule_.period_of_solve_step(snap.state_seq) : solves_;
    const auto mig = migrants(n);
    if (n > 0) book_.forget_before(n - 1);  // every period, also one whose migration was skipped
    const auto t0 = Clock::now();
    const uvms::opt::Solution sol = solver_->solve(snap, n, mig);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    un::to_message(sol.gains, msg_);
    msg_.t_ns(snap.t_ns);
    msg_.solve_time_ms(ms);
    msg_.evaluations(sol.evals);
    gains_out_->write(msg_);
    solved_any_ = true;
    snapshots_.solved(snap.state_seq);
    last_period_ = n;
    ++solves_;
    feasible_ += sol.eval.feasible ? 1 : 0;
    below_seed_ += sol.gains.cost < sol.gains.seed_cost ? 1 : 0;
    solve_ms_.push_back(ms);
    evals_.push_back(static_cast<double>(sol.evals));
    gammas_.push_back(sol.gains.gamma);
    rt_.health().set_progress(snap.t_ns, snap.state_seq);
  }

  void write_metrics() {
    if (gains_out_) rt_.metrics()["published"] = {{"uvms/gains", gains_out_->written()}};
    auto& m = rt_.metrics()["optimizer"];
    m["instance"] = instance_;
    m["algorithm"] = std::string(uvms::config::enum_name(s_.optimizer.algorithm));
    m["solves"] = solves_;
    m["feasible_solves"] = feasible_;
    m["below_seed_solves"] = below_seed_;
    m["migrants_used"] = migrations_;
    m["late_migrations"] = late_migrations_;
    m["solve_ms"] = {
        {"p50", percentile(solve_ms_, 0.5)},
        {"p99", percentile(solve_ms_, 0.99)},
        {"max", solve_ms_.empty() ? 0.0 : *std::max_element(solve_ms_.begin(), solve_ms_.end())}};
    m["evals_p50"] = percentile(evals_, 0.5);
    m["gamma"] = {
        {"p50", percentile(gammas_, 0.5)},
        {"min", gammas_.empty() ? 0.0 : *std::min_element(gammas_.begin(), gammas_.end())}};
    if (instance_ == 0) {  // one instance speaks for the run's summary.json
      auto& sum = rt_.metrics()["summary"];
      sum["algorithm"] = std::string(uvms::config::enum_name(s_.optimizer.algorithm));
      sum["optimizer_solve_ms"] = {{"p50", percentile(solve_ms_, 0.5)},
                                   {"p99", percentile(solve_ms_, 0.99)}};
      sum["optimizer_evals"] = {{"p50", percentile(evals_, 0.5)}};
      sum["optimizer_solves"] = solves_;
      // Solves whose cost beat the feasible seed's on the same snapshot (this instance's).
      sum["optimizer_below_seed"] =
          solves_ == 0 ? 0.0 : static_cast<double>(below_seed_) / static_cast<double>(solves_);
    }
  }

  un::NodeRuntime& rt_;
  const uvms::config::Scenario& s_;
  int instance_;
  int instances_;
  uvms::lockstep::GainsSchedule schedule_;
  bool lockstep_;
  uvms::lockstep::GainsBook book_;
  uvms::model::ModelParams truth_;
  std::optional<uvms::model::Model> nominal_;
  std::optional<uvms::opt::GainsSolver> solver_;
  std::optional<ud::Reader<uvms::State>> states_;
  std::optional<ud::Reader<uvms::Reference>> references_;
  std::optional<ud::Reader<uvms::Estimate>> estimates_;
  std::optional<ud::Reader<uvms::Gains>> gains_in_;
  std::optional<ud::Writer<uvms::Gains>> gains_out_;
  uvms::lockstep::SnapshotAssembler snapshots_;  // after schedule_ and lockstep_
  uvms::Gains msg_;
  bool solved_any_ = false;
  std::uint64_t last_period_ = 0;
  std::uint64_t solves_ = 0, feasible_ = 0, below_seed_ = 0, migrations_ = 0, late_migrations_ = 0;
  std::vector<double> solve_ms_, evals_, gammas_;
};

// `compare` and `solve-bench`: offline tools on the in-process harness.
int run_tool(int argc, char** argv) {
  const std::string sub = argv[1];
  CLI::App app{sub == "compare"
                   ? "uvms-optimizer compare: the paper's Case 2 (every algorithm on the same "
                     "snapshots, equal evaluation budgets, ratios to reference)"
                   : "uvms-optimizer solve-bench: solves per second on saved snapshots",
               "uvms-optimizer " + sub};
  std::filesystem::path scenario;
  std::vector<std::string> sets;
  app.add_option("--scenario", scenario, "scenario file")->required(sub == "compare");
  app.add_option("--set", sets, "key.path=value override (repeatable)");
  try {
    if (sub == "compare") {
      uvms::opt::CompareArgs a;
      app.add_option("--out", a.out, "output folder (compare.json, fig8_compare.png)")->required();
      app.add_option("--algorithms", a.algorithms, "subset (default: all)")->delimiter(',');
      app.add_option("--max-evals", a.max_evals,
                     "budget per solve (default: compare.max_evals, else optimizer.max_evals)");
      app.add_flag("--full-budget", a.full_budget, "Table 4's full budget on 3 snapshots");
      app.add_flag("--quiet", a.quiet, "no progress lines");
      app.parse(argc - 1, argv + 1);
      a.scenario = scenario;
      a.sets = sets;
      return uvms::opt::run_compare(a);
    }
    uvms::opt::SolveBenchArgs a;
    app.add_option("--snapshots", a.snapshots, "snapshots.json written by compare")->required();
    app.add_option("--solves", a.solves, "solves to time");
    app.add_option("--max-evals", a.max_evals, "budget per solve (default: optimizer.max_evals)");
    app.add_option("--instance", a.instance, "instance id (seed)");
    app.add_option("--json", a.out_json, "write the figures here");
    app.parse(argc - 1, argv + 1);
    a.scenario = scenario.empty() ? std::filesystem::path(UVMS_SCENARIO_DEFAULT) : scenario;
    a.sets = sets;
    return uvms::opt::run_solve_bench(a);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const uvms::config::ConfigError& e) {  // bad scenario or override
    std::fprintf(stderr, "uvms-optimizer %s: %s\n", sub.c_str(), e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "uvms-optimizer %s: %s\n", sub.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-optimizer %s: %s\n", sub.c_str(), e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 &&
      (std::strcmp(argv[1], "compare") == 0 || std::strcmp(argv[1], "solve-bench") == 0)) {
    return run_tool(argc, argv);
  }
  return un::run_node(argc, argv,
                      {.name = "optimizer",
                       .about = "uvms-optimizer: online gains optimiser (uvms/state, "
                                "uvms/reference, uvms/estimate -> uvms/gains). Tools: "
                                "`uvms-optimizer compare --help`, `uvms-optimizer solve-bench "
                                "--help`"},
                      [](un::NodeRuntime& rt) { return OptimizerNode(rt).run(); });
}

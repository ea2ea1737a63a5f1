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
#include <memory>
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

// One optimiser process of the pool (DESIGN.md section 10.6): it solves for every vehicle it
// serves (config::serves), each with its own snapshots, solver, warm start and migration book,
// so that each vehicle's solutions are those of a run of that vehicle alone.
class OptimizerNode {
 public:
  explicit OptimizerNode(un::NodeRuntime& rt)
      : rt_(rt),
        s_(rt.scenario()),
        instance_(s_.optimizer.instance),
        schedule_(uvms::lockstep::gains_schedule(s_)),
        lockstep_(s_.clock == uvms::config::Clock::kLockstep) {
    if (s_.optimizer.instances > 0 && instance_ >= s_.optimizer.instances) {
      throw std::invalid_argument("optimizer.instance " + std::to_string(instance_) +
                                  " must be below optimizer.instances " +
                                  std::to_string(s_.optimizer.instances));
    }
    const bool optimised = uvms::control::law_traits(s_.controller.law).optimised;
    for (const auto v : uvms::config::fleet_vehicles(s_)) {
      if (!optimised || !uvms::config::serves(s_, instance_, v)) continue;
      uvms::config::Scenario sv = s_;
      sv.vehicle = v;
      work_.push_back(std::make_unique<Work>(std::move(sv), schedule_, lockstep_));
    }
  }

  int run() {
    if (work_.empty()) {
      // Nothing to optimise: stay up (compose keeps the process list) but publish nothing.
      rt_.health().set_state(uvms::NODE_RUNNING,
                             std::string("idle: law ") +
                                 std::string(uvms::config::enum_name(s_.controller.law)) +
                                 (s_.optimizer.instances == 0 ? " with optimizer.instances 0"
                                  : uvms::control::law_traits(s_.controller.law).optimised
                                      ? " (no vehicle for this instance)"
                                      : " takes no optimised gains"));
      while (!rt_.wait_for_stop(1s)) {
      }
      write_metrics();
      return 0;
    }
    truth_ = uvms::model::load_model_params(s_);
    nominal_.emplace(uvms::model::nominal_params(truth_, s_));
    for (auto& w : work_) w->solver.emplace(*nominal_, w->s, instance_);
    auto& p = rt_.participant();
    references_.emplace(p, ud::topics::kReference, ud::topics::kReference.reader_all_profile,
                        ud::EndpointOptions{}, rt_.intake().gate(ud::topics::kReference));
    estimates_.emplace(p, ud::topics::kEstimate, ud::topics::kEstimate.reader_all_profile,
                       ud::EndpointOptions{}, rt_.intake().gate(ud::topics::kEstimate));
    gains_in_.emplace(p, ud::topics::kGains, ud::topics::kGains.reader_all_profile,
                      ud::EndpointOptions{}, rt_.intake().gate(ud::topics::kGains));
    gains_out_.emplace(p, ud::topics::kGains);
    // Reference 0 and estimate 0 must not be lost (VOLATILE streams): our readers match their
    // writers (every vehicle's controller and observer) before we subscribe to uvms/state,
    // which the plants count before they publish state 0; the controllers and the observers
    // wait for our readers on their side before they write reference 0 and estimate 0.
    const auto discovery = seconds(s_.dds.discovery_timeout_s);
    const auto per_vehicle = uvms::config::fleet_vehicles(s_).size();
    references_->wait_for_writers(per_vehicle, discovery);
    estimates_->wait_for_writers(per_vehicle, discovery);
    states_.emplace(p, ud::topics::kState, ud::topics::kState.reader_all_profile,
                    ud::EndpointOptions{}, rt_.intake().gate(ud::topics::kState));
    for (auto& w : work_) {
      w->msg.vehicle(w->s.vehicle);
      w->msg.instance(static_cast<std::uint32_t>(instance_));
      w->msg.algorithm(static_cast<uvms::Algorithm>(static_cast<int>(s_.optimizer.algorithm) + 1));
    }
    rt_.health().set_state(uvms::NODE_RUNNING, "waiting for the first snapshot");

    while (!rt_.stop_requested()) {
      const auto r = states_->wait(50ms);
      if (r == ud::WaitResult::kShutdown) break;
      drain();
      for (auto& w : work_) {
        if (auto snap = w->snapshots.take()) solve(*w, *snap);
      }
    }
    gains_out_->wait_for_acknowledgments(1s);
    write_metrics();
    rt_.results_ready(0);  // before the endpoints are deleted
    return 0;
  }

 private:
  // What this process keeps for one vehicle it solves for.
  struct Work {
    Work(uvms::config::Scenario scenario, const uvms::lockstep::GainsSchedule& schedule,
         bool lockstep)
        : s(std::move(scenario)),
          islands(uvms::config::islands_of(s, s.vehicle)),
          book(islands),
          snapshots(s, schedule, lockstep) {}
    uvms::config::Scenario s;  // vehicle = this vehicle: its seed, start and object
    int islands;               // the instances solving for it (migration between them)
    uvms::lockstep::GainsBook book;
    uvms::lockstep::SnapshotAssembler snapshots;
    std::optional<uvms::opt::GainsSolver> solver;
    uvms::Gains msg;
    bool solved_any = false;
    std::uint64_t last_period = 0;
    std::uint64_t solves = 0;
  };

  Work* work_for(std::uint32_t vehicle) {
    for (auto& w : work_) {
      if (w->s.vehicle == vehicle) return w.get();
    }
    return nullptr;
  }

  void drain() {
    states_->take_all([&](const uvms::State& m) {
      if (auto* w = work_for(m.vehicle())) {
        w->snapshots.add_state(m.seq(), m.t_ns(), vec12(m.q()), vec12(m.dq()));
      }
    });
    references_->take_all([&](const uvms::Reference& m) {
      if (auto* w = work_for(m.vehicle())) {
        w->snapshots.add_reference(m.state_seq(), vec12(m.q_d()), vec12(m.dq_d()),
                                   vec12(m.ddq_d()));
      }
    });
    estimates_->take_all([&](const uvms::Estimate& m) {
      if (auto* w = work_for(m.vehicle())) w->snapshots.add_estimate(m.state_seq(), vec12(m.tau_c()));
    });
    // Kept for lockstep migration only (realtime never migrates): the book grew by every
    // gains message of the run in realtime, 0.6 MB a minute (bench/soak.sh).
    gains_in_->take_all([&](const uvms::Gains& m) { keep_for_migration(m); });
  }

  void keep_for_migration(const uvms::Gains& m) {
    auto* w = work_for(m.vehicle());
    if (w != nullptr && migrates(*w)) w->book.add(un::from_message(m));
  }

  bool migrates(const Work& w) const { return lockstep_ && w.islands >= 2; }

  // Lockstep migration: the other islands' solutions of period n - 1 for this vehicle.
  std::vector<std::vector<double>> migrants(Work& w, std::uint64_t n) {
    std::vector<std::vector<double>> out;
    if (!migrates(w) || n == 0 || !w.solved_any || w.last_period + 1 != n) return out;
    const auto others = [&] { return uvms::lockstep::migrants_available(w.book, n, instance_); };
    const auto deadline = Clock::now() + seconds(s_.optimizer.timeout_s);
    while (others() < w.islands - 1 && Clock::now() < deadline && !rt_.stop_requested()) {
      gains_in_->wait(50ms);
      gains_in_->take_all([&](const uvms::Gains& m) { keep_for_migration(m); });
    }
    if (others() < w.islands - 1) ++late_migrations_;
    out = uvms::lockstep::migrants(w.book, n, instance_, w.solver->evaluator());
    migrations_ += out.size();
    return out;
  }

  void solve(Work& w, const uvms::opt::Snapshot& snap) {
    if (!first_solve_done_) {
      // uvms/gains keeps one sample per instance for late joiners: the readers the plants wait
      // for (recorder, observers, controllers, ...) and the other islands must be matched
      // before the first solution goes out, or they would see only the newest. At most 2 s: a
      // state reader that does not read gains (a test's) must not stall the run.
      // (+ 1: this process's own migration reader matches its writer too.)
      const auto want = uvms::config::state_readers_in_graph(s_) +
                        static_cast<std::size_t>(std::max(0, s_.optimizer.instances));
      gains_out_->wait_for_readers(
          want, std::min(seconds(s_.dds.discovery_timeout_s), std::chrono::nanoseconds(2s)));
      first_solve_done_ = true;
    }
    const std::uint64_t n = lockstep_ ? schedule_.period_of_solve_step(snap.state_seq) : w.solves;
    const auto mig = migrants(w, n);
    if (n > 0) w.book.forget_before(n - 1);  // every period, also one whose migration was skipped
    const auto t0 = Clock::now();
    const uvms::opt::Solution sol = w.solver->solve(snap, n, mig);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    un::to_message(sol.gains, w.msg);
    w.msg.t_ns(snap.t_ns);
    w.msg.solve_time_ms(ms);
    w.msg.evaluations(sol.evals);
    gains_out_->write(w.msg);
    w.solved_any = true;
    w.snapshots.solved(snap.state_seq);
    w.last_period = n;
    ++w.solves;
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
    m["vehicles"] = nlohmann::json::object();  // solves per vehicle served
    for (const auto& w : work_) m["vehicles"][std::to_string(w->s.vehicle)] = w->solves;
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
  uvms::lockstep::GainsSchedule schedule_;
  bool lockstep_;
  std::vector<std::unique_ptr<Work>> work_;  // stable: SnapshotAssembler keeps its scenario
  uvms::model::ModelParams truth_;
  std::optional<uvms::model::Model> nominal_;
  std::optional<ud::Reader<uvms::State>> states_;
  std::optional<ud::Reader<uvms::Reference>> references_;
  std::optional<ud::Reader<uvms::Estimate>> estimates_;
  std::optional<ud::Reader<uvms::Gains>> gains_in_;
  std::optional<ud::Writer<uvms::Gains>> gains_out_;
  bool first_solve_done_ = false;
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

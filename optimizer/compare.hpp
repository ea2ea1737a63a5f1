#pragma once
// `uvms-optimizer compare` (the paper's Case 2, DESIGN.md section 7) and `uvms-optimizer
// solve-bench`, on snapshots of an in-process harness run (sim/simulation.hpp, no DDS).
//
// compare: collects snapshots, then runs every algorithm cold on every snapshot at an equal
// evaluation budget and reports cost against evaluations (first) and milliseconds (second),
// each cost also as the ratio to `reference` (the best attainable value of the same function)
// on that snapshot. Writes OUT/compare.json, OUT/snapshots.json and the Fig. 8 plot
// OUT/fig8_compare.png (optimizer/plot_compare.py).
//
// solve-bench: solves per second of one optimiser instance on saved snapshots, outside a run
// (bench/optimizer_scaling.sh runs it alone and as concurrent pinned processes).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "optimizer/evaluation.hpp"

namespace uvms::opt {

struct CompareArgs {
  std::filesystem::path scenario;
  std::vector<std::string> sets;        ///< `key.path=value` overrides
  std::filesystem::path out;            ///< output folder (created)
  std::vector<std::string> algorithms;  ///< empty = all; `reference` always runs (the ratios)
  std::uint64_t max_evals = 0;          ///< 0 = optimizer.compare.max_evals, else optimizer.max_evals
  bool full_budget = false;             ///< Table 4's full budget on 3 snapshots
  bool quiet = false;                   ///< no progress lines (the final table is printed)
};

/// Returns a process exit code; throws std::invalid_argument / std::runtime_error with
/// one-line messages on bad input (config::ConfigError for the scenario's own errors).
int run_compare(const CompareArgs& args);

struct SolveBenchArgs {
  std::filesystem::path scenario;
  std::vector<std::string> sets;
  std::filesystem::path snapshots;  ///< snapshots.json; empty = collect from the scenario
  std::uint64_t solves = 50;
  std::uint64_t max_evals = 0;      ///< 0 = optimizer.max_evals
  int instance = 0;
  std::filesystem::path out_json;   ///< empty = print only
};

/// Solves `solves` times (warm-started, cycling through the snapshots, one period each) with
/// the scenario's algorithm; prints one line `solve-bench: {json}` and optionally writes the
/// JSON {solves, seconds, solves_per_s, nproc, evals, ...}.
int run_solve_bench(const SolveBenchArgs& args);

/// Snapshot JSON I/O (used by both). Doubles round-trip bit-exactly; non-finite values are
/// rejected on write. read_snapshots throws std::runtime_error `FILE: REASON`.
void write_snapshots(const std::filesystem::path& file, const std::vector<Snapshot>& snapshots);
std::vector<Snapshot> read_snapshots(const std::filesystem::path& file);

/// Snapshots of a harness run of scenario s (run with optimizer.instances = 0, so on the
/// default gains): every compare.snapshot_every_s of sim time from t = 0, plus, for each
/// disturbance step at t_s (when the disturbance is enabled), the state just before it (the
/// last state with t < t_s) and just after it (the first state the step has acted on: the step
/// is sampled at the first k with t_k >= t_s and shows in state k + 1), sorted by k, without
/// duplicates, within the run.
std::vector<Snapshot> collect_snapshots(const config::Scenario& s);

}  // namespace uvms::opt

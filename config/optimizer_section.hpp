#pragma once
// `optimizer:` the online gains optimiser (DESIGN.md sections 3 and 7).

#include <array>
#include <string_view>

#include "config/schema.hpp"

namespace uvms::config {

enum class OptAlgorithm { kWolfPack, kGwo, kPso, kGa, kAco, kKleinman, kReference };

template <>
struct EnumTraits<OptAlgorithm> {
  static constexpr std::array<std::string_view, 7> kNames{
      "wolf_pack", "gwo", "pso", "ga", "aco", "kleinman", "reference"};
};

/// The paper's Table 4 (defaults) for `wolf_pack`.
struct WolfPackSection {
  int num_max = 100;    ///< global iterations
  int n = 200;          ///< wolves
  int t_max = 100;      ///< searching repetitions
  int k_max = 10;       ///< running steps
  int e_max = 20;       ///< attacking steps
  double alpha = 0.7;   ///< searching-wolf fraction
  double omega = 50;    ///< distance determinant factor
  double s = 0.01;      ///< step length factor
  double beta = 0.5;    ///< renewal fraction of the encircling wolves
  bool operator==(const WolfPackSection&) const = default;
};

template <class Archive>
void Visit(Archive& a, WolfPackSection& s) {
  a.Field("num_max", s.num_max, {.min = 1, .max = 1000000, .help = "global iterations (Table 4: 100)"});
  a.Field("n", s.n, {.min = 4, .max = 100000, .help = "wolves (Table 4: 200)"});
  a.Field("t_max", s.t_max, {.min = 1, .max = 100000, .help = "searching repetitions (Table 4: 100)"});
  a.Field("k_max", s.k_max, {.min = 1, .max = 100000, .help = "running steps (Table 4: 10)"});
  a.Field("e_max", s.e_max, {.min = 1, .max = 100000, .help = "attacking steps (Table 4: 20)"});
  a.Field("alpha", s.alpha, {.min = 0, .max = 1, .min_exclusive = true, .max_exclusive = true,
                             .help = "searching-wolf fraction (Table 4: 0.7)"});
  a.Field("omega", s.omega, {.min = 0, .min_exclusive = true, .help = "distance determinant factor (Table 4: 50)"});
  a.Field("s", s.s, {.min = 0, .max = 1, .min_exclusive = true, .help = "step length factor (Table 4: 0.01)"});
  a.Field("beta", s.beta, {.min = 0, .max = 1, .help = "renewal fraction (Table 4: 0.5)"});
}

/// `optimizer.compare:` the Case 2 comparison (`uvms-optimizer compare`).
struct CompareSection {
  double snapshot_every_s = 2.0;  ///< plus just before and after each disturbance step
  int max_evals = 0;              ///< per solve; 0 = optimizer.max_evals
  int repeats = 1;                ///< seeds per algorithm and snapshot
  int reference_starts = 20;      ///< CMA-ES starts of `reference`'s cross-check
  int reference_start_evals = 20000;  ///< budget of each CMA-ES start
  bool operator==(const CompareSection&) const = default;
};

template <class Archive>
void Visit(Archive& a, CompareSection& s) {
  a.Field("snapshot_every_s", s.snapshot_every_s,
          {.unit = "s", .min = 0, .min_exclusive = true, .help = "snapshot spacing (plus each disturbance step)"});
  a.Field("max_evals", s.max_evals, {.min = 0, .max = 100000000, .help = "budget per solve; 0 = optimizer.max_evals"});
  a.Field("repeats", s.repeats, {.min = 1, .max = 100, .help = "seeds per algorithm and snapshot"});
  a.Field("reference_starts", s.reference_starts, {.min = 0, .max = 1000, .help = "CMA-ES starts of reference's cross-check"});
  a.Field("reference_start_evals", s.reference_start_evals,
          {.min = 100, .max = 100000000, .help = "evaluations per CMA-ES start"});
}

struct OptimizerSection {
  OptAlgorithm algorithm = OptAlgorithm::kWolfPack;
  int instances = 0;           ///< optimiser processes; 0 = none (default gains stay)
  int instance = 0;            ///< this process's instance id (set per process by --set)
  double period_s = 0.1;       ///< lockstep: a solve every period of sim time
  int max_evals = 20000;       ///< evaluation budget per solve
  double horizon_s = 0.2;      ///< constraint (21) prediction horizon
  int horizon_points = 20;     ///< points on it (t = 0 .. horizon_s)
  double max_spectral_radius = 0.99;  ///< sampled loop per DOF
  double kappa = 100;          ///< disturbance-rate bound of (20), reported only (N/s)
  int population = 50;         ///< pagmo algorithms' population
  double timeout_s = 10.0;     ///< lockstep: wall-clock wait for a late optimiser before degrading
  bool seed_start = true;      ///< put the feasible Riccati seed among every solve's starts
  WolfPackSection wolf_pack{};
  CompareSection compare{};
  bool operator==(const OptimizerSection&) const = default;
};

template <class Archive>
void Visit(Archive& a, OptimizerSection& s) {
  a.Field("algorithm", s.algorithm, {.help = "optimisation algorithm (DESIGN.md section 7)"});
  a.Field("instances", s.instances, {.min = 0, .max = 32, .help = "optimiser processes (islands); 0 = none"});
  a.Field("instance", s.instance, {.min = 0, .max = 31, .help = "this process's instance id"});
  a.Field("period_s", s.period_s, {.unit = "s", .min = 0.001, .max = 1000, .help = "lockstep: one solve per period of sim time"});
  a.Field("max_evals", s.max_evals, {.min = 10, .max = 100000000, .help = "evaluation budget per solve"});
  a.Field("horizon_s", s.horizon_s, {.unit = "s", .min = 0, .max = 100, .help = "torque-constraint prediction horizon"});
  a.Field("horizon_points", s.horizon_points, {.min = 1, .max = 1000, .help = "points on the horizon"});
  a.Field("max_spectral_radius", s.max_spectral_radius,
          {.min = 0, .max = 1, .min_exclusive = true, .help = "sampled-loop spectral radius bound per DOF"});
  a.Field("kappa", s.kappa, {.unit = "N/s", .min = 0, .help = "disturbance-rate bound of (20), reported only"});
  a.Field("population", s.population, {.min = 5, .max = 100000, .help = "population of the pagmo algorithms"});
  a.Field("timeout_s", s.timeout_s,
          {.unit = "s", .min = 0, .max = 3600, .min_exclusive = true,
           .help = "wall-clock wait for a late optimiser's gains before degrading (keep the current gains)"});
  a.Field("seed_start", s.seed_start,
          {.help = "start every solve from the feasible Riccati seed too (false: a poor start, for tests)"});
  a.Field("wolf_pack", s.wolf_pack, {.help = "wolf_pack parameters (Table 4)"});
  a.Field("compare", s.compare, {.help = "uvms-optimizer compare (Case 2)"});
}

}  // namespace uvms::config

// The control side, one computation per benchmark, on the grasp scenario
// (deploy/scenarios/grasp.yaml: law proposed, 15 % uncertainty, 1 ms period):
//
//   BM_LawStep         ControlLaw::compute (law proposed: CTC + NDO + H-infinity)   <= 10 us
//   BM_ControllerStep  Controller::step: reference generator + law (+ statistics)
//   BM_ReferenceStep   ReferenceGenerator::step alone (second-order CLIK, three tasks)
//   BM_NdoStep         Ndo::step (implicit Euler, one 12x12 LLT)                      <= 10 us
//   BM_EstimatorStep   Estimator::step: T(q)^T tau_applied + Ndo::step (what the node runs)
//   BM_HarnessStep     Simulation::step: plant (RK4, truth) + controller + observer; counter
//                      "real_time_factor" = 1 ms / wall time per step (the harness's speed-up
//                      over real time, without DDS)
//
// Inputs are realistic: the states, estimates and references of the first kRecordS seconds
// of an in-process harness run of the grasp scenario (the path start, the first disturbance
// step at 5 s); every benchmark cycles through them. The reference generator and the
// controller keep their own time (t = k dt, k increasing), as in a run.
//
// Counter "allocs_per_step": heap allocations per iteration inside the timed loop. This
// binary interposes the C allocator (glibc; operator new and Eigen's aligned_malloc end in
// malloc), as plant_step_bench.cpp does, so every allocation of any code is seen. Expected: 0.
//
// Parameters: model/uvms_params.yaml and deploy/scenarios/grasp.yaml of the source tree
// (UVMS_SOURCE_DIR), or the files named by the environment variables UVMS_PARAMS and
// UVMS_SCENARIO.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <vector>

#include "config/loader.hpp"
#include "controller/controller.hpp"
#include "controller/gains.hpp"
#include "controller/laws.hpp"
#include "controller/reference.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "observer/estimator.hpp"
#include "observer/ndo.hpp"
#include "sim/simulation.hpp"

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define UVMS_BENCH_COUNT_MALLOC 1
extern "C" {
void* __libc_malloc(std::size_t size) noexcept;
void* __libc_calloc(std::size_t n, std::size_t size) noexcept;
void* __libc_realloc(void* p, std::size_t size) noexcept;
void* __libc_memalign(std::size_t alignment, std::size_t size) noexcept;
}
namespace {
std::atomic<long> g_allocs{0};
inline void note() { g_allocs.fetch_add(1, std::memory_order_relaxed); }
}  // namespace
extern "C" {
void* malloc(std::size_t size) noexcept {
  note();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  note();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  note();
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  note();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  note();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}
#else
#define UVMS_BENCH_COUNT_MALLOC 0
namespace {
std::atomic<long> g_allocs{0};
}
#endif

#ifndef UVMS_SOURCE_DIR
#define UVMS_SOURCE_DIR "."
#endif

namespace {

namespace um = uvms::model;
namespace uc = uvms::config;
namespace ucl = uvms::control;
namespace uo = uvms::observer;
namespace us = uvms::sim;
using um::Vec12;

/// Seconds of the grasp run whose states feed the benchmarks.
constexpr double kRecordS = 6.0;

std::filesystem::path env_path(const char* var, const char* fallback) {
  const char* env = std::getenv(var);
  return std::filesystem::path(env != nullptr ? env : fallback);
}

/// One step of the recorded run: what each component saw at state k.
struct Record {
  std::uint64_t k = 0;
  Vec12 q = Vec12::Zero(), dq = Vec12::Zero();
  Vec12 tau_applied = Vec12::Zero();  ///< body frame, over the step that ended at k
  Vec12 tau_q = Vec12::Zero();        ///< T(q)^T tau_applied (what Ndo::step takes)
  um::Vec3 ee = um::Vec3::Zero();
  Vec12 q_d = Vec12::Zero(), dq_d = Vec12::Zero(), ddq_d = Vec12::Zero();
  Vec12 estimate_prev = Vec12::Zero();  ///< estimate k-1 (the controller's input)
  bool have_estimate = false;
};

struct Setup {
  uc::Scenario scenario;
  um::ModelParams truth_params;
  um::Model nominal;
  double dt = 1e-3;
  std::vector<Record> records;

  Setup()
      : scenario(uc::load_scenario(
            env_path("UVMS_SCENARIO", UVMS_SOURCE_DIR "/deploy/scenarios/grasp.yaml"))),
        truth_params(um::load_model_params(
            env_path("UVMS_PARAMS", UVMS_SOURCE_DIR "/model/uvms_params.yaml"))),
        nominal(um::nominal_params(truth_params, scenario)) {
    uc::Scenario s = scenario;
    s.duration_s = kRecordS;
    us::Simulation sim(s, truth_params);
    dt = sim.dt();
    um::Mat12 T;
    Vec12 prev = Vec12::Zero();
    bool have_prev = false;
    sim.run([&](const us::StepView& v) {
      Record r;
      r.k = v.k;
      r.q = v.state->q;
      r.dq = v.state->dq;
      r.tau_applied = v.state->tau_applied;
      um::velocity_transform(r.q, T);
      r.tau_q = T.transpose() * r.tau_applied;
      r.ee = v.state->ee_position;
      r.q_d = v.reference->q_d;
      r.dq_d = v.reference->dq_d;
      r.ddq_d = v.reference->ddq_d;
      r.estimate_prev = prev;
      r.have_estimate = have_prev;
      prev = *v.estimate;
      have_prev = true;
      records.push_back(r);
    });
  }
};

const Setup& setup() {
  static const Setup s;
  return s;
}

void report(benchmark::State& state, long allocs) {
  state.counters["allocs_per_step"] =
      benchmark::Counter(static_cast<double>(allocs) / static_cast<double>(state.iterations()));
  state.counters["malloc_counted"] = UVMS_BENCH_COUNT_MALLOC;
}

void BM_LawStep(benchmark::State& state) {
  const Setup& s = setup();
  ucl::ControlLaw law(s.nominal, uc::ControlLaw::kProposed, s.scenario.controller,
                      s.scenario.plant);
  law.set_gains(ucl::default_gains(s.scenario.gains, s.scenario.hinf));
  std::vector<ucl::LawInput> inputs;
  inputs.reserve(s.records.size());
  for (const Record& r : s.records) {
    ucl::LawInput in;
    in.q = r.q;
    in.dq = r.dq;
    in.q_d = r.q_d;
    in.dq_d = r.dq_d;
    in.ddq_d = r.ddq_d;
    in.tau_c = r.estimate_prev;
    in.have_estimate = r.have_estimate;
    inputs.push_back(in);
  }
  std::size_t i = 0;
  const long before = g_allocs.load();
  for (auto _ : state) {
    const ucl::LawOutput& out = law.compute(inputs[i], s.dt);
    benchmark::DoNotOptimize(out.tau_body.data());
    if (++i == inputs.size()) i = 0;
  }
  report(state, g_allocs.load() - before);
}

void BM_ControllerStep(benchmark::State& state) {
  const Setup& s = setup();
  ucl::Controller controller(s.nominal, s.scenario, s.records.front().q, s.dt);
  std::uint64_t k = 0;
  std::size_t i = 0;
  const long before = g_allocs.load();
  for (auto _ : state) {
    const Record& r = s.records[i];
    const ucl::LawOutput& out =
        controller.step(k, r.q, r.dq, r.have_estimate ? &r.estimate_prev : nullptr, r.ee);
    benchmark::DoNotOptimize(out.tau_body.data());
    ++k;
    if (++i == s.records.size()) i = 0;
  }
  report(state, g_allocs.load() - before);
}

void BM_ReferenceStep(benchmark::State& state) {
  const Setup& s = setup();
  const uc::Scenario& sc = s.scenario;
  ucl::ReferenceGenerator gen(s.nominal, sc.target, sc.reference, sc.initial, sc.plant,
                              s.records.front().q, s.dt);
  std::uint64_t k = 0;
  const long before = g_allocs.load();
  for (auto _ : state) {
    const ucl::ReferenceSample& r = gen.step(static_cast<double>(k) * s.dt);
    benchmark::DoNotOptimize(r.ddq_d.data());
    ++k;
  }
  report(state, g_allocs.load() - before);
}

void BM_NdoStep(benchmark::State& state) {
  const Setup& s = setup();
  const Record& r0 = s.records.front();
  // The bandwidths the Estimator settles on (the bandwidth rule at state 0).
  const uo::Estimator ref(s.nominal, s.scenario, r0.q, r0.dq, s.dt);
  uo::Ndo ndo(s.nominal, s.scenario.observer, r0.q, ref.bandwidth_limit().lambda);
  ndo.reset(r0.dq);
  std::size_t i = 1;
  long rejected = 0;
  const long before = g_allocs.load();
  for (auto _ : state) {
    const Record& r = s.records[i];
    rejected += ndo.step(r.q, r.dq, r.tau_q, s.dt) == uo::NdoStatus::kOk ? 0 : 1;
    benchmark::DoNotOptimize(ndo.tau_c().data());
    if (++i == s.records.size()) i = 1;
  }
  report(state, g_allocs.load() - before);
  state.counters["rejected"] = static_cast<double>(rejected);
}

void BM_EstimatorStep(benchmark::State& state) {
  const Setup& s = setup();
  const Record& r0 = s.records.front();
  uo::Estimator est(s.nominal, s.scenario, r0.q, r0.dq, s.dt);
  std::size_t i = 1;
  long rejected = 0;
  const long before = g_allocs.load();
  for (auto _ : state) {
    const Record& r = s.records[i];
    rejected += est.step(r.q, r.dq, r.tau_applied) == uo::NdoStatus::kOk ? 0 : 1;
    benchmark::DoNotOptimize(est.estimate().data());
    if (++i == s.records.size()) i = 1;
  }
  report(state, g_allocs.load() - before);
  state.counters["rejected"] = static_cast<double>(rejected);
}

void BM_HarnessStep(benchmark::State& state) {
  const Setup& s = setup();
  uc::Scenario sc = s.scenario;
  sc.duration_s = 1e6;  // never done() within a benchmark run (the schema's maximum)
  auto sim = std::make_unique<us::Simulation>(sc, s.truth_params);
  sim->step();  // step 0 constructs the controller and the observer
  const long before = g_allocs.load();
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const us::StepView& v = sim->step();
    benchmark::DoNotOptimize(v.command);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report(state, g_allocs.load() - before);
  // Simulated time over wall-clock time: 1 ms per step / wall time per step.
  state.counters["real_time_factor"] =
      wall > 0 ? sim->dt() * static_cast<double>(state.iterations()) / wall : 0.0;
}

}  // namespace

BENCHMARK(BM_LawStep)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ControllerStep)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ReferenceStep)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NdoStep)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EstimatorStep)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HarnessStep)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMicrosecond);

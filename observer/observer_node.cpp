// uvms-observer: the NDO as a DDS node (DESIGN.md sections 3 and 5).
//
//   reads  uvms/state (every sample, in order)
//   writes uvms/estimate (state_seq = the state it was computed from), uvms/health
//
// State k -> estimate k: the observer starts from state 0 (estimate 0 = 0) and steps to each
// later state with the torque applied over the step that ended there, exactly as the
// in-process harness does (observer::Estimator), so a lockstep run over DDS and the harness
// agree bit for bit. No state within dds.liveness_timeout_s: health degraded, keep waiting.
#include <atomic>
#include <chrono>
#include <optional>

#include "dds/endpoint.hpp"
#include "dds/node.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "observer/estimator.hpp"
#include "plant/plant.hpp"

using namespace std::chrono_literals;
namespace ud = uvms::dds;
using uvms::model::Vec12;

namespace {

template <class A>
Vec12 vec12(const A& a) {
  Vec12 v;
  for (int i = 0; i < 12; ++i) v(i) = a[static_cast<std::size_t>(i)];
  return v;
}

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

int run(ud::NodeRuntime& rt) {
  const auto& s = rt.scenario();
  const uvms::model::ModelParams truth = uvms::model::load_model_params(s);
  const uvms::model::Model nominal(uvms::model::nominal_params(truth, s));
  const double dt = static_cast<double>(uvms::plant::plant_options(s.plant).dt_ns) * 1e-9;

  ud::Writer<uvms::Estimate> estimates(rt.participant(), ud::topics::kEstimate);
  // Estimate 0 must reach the controller: match it before state 0 can arrive (the plant
  // waits for its state readers, of which this is one). Without a controller, go on.
  rt.health().set_state(uvms::NODE_RUNNING, "waiting for a uvms/estimate reader");
  estimates.wait_for_readers(1, seconds(s.dds.discovery_timeout_s));

  // Everything below is touched only by the reader's callback (serialised) until the reader
  // is destroyed; the main thread reads the atomics.
  std::optional<uvms::observer::Estimator> est;
  uvms::Estimate out;
  out.vehicle(s.vehicle);
  std::uint64_t rejected = 0, gaps = 0, last_seq = 0, condition_failures = 0;
  double min_margin22 = 1e300, max_discrete = 0;
  std::atomic<std::uint64_t> steps{0};
  std::atomic<std::int64_t> last_wall_ns{0};
  constexpr std::uint64_t kCheckEvery = 100;  // the conditions at 10 Hz of simulated time
  const auto wall_now = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };

  // State k -> estimate k on the receive thread: one thread hand-off less per lockstep step
  // (bench/README.md, "Where the lockstep step goes").
  auto on_state = [&](const uvms::State& st) {
    if (st.vehicle() != s.vehicle) return;
    const Vec12 q = vec12(st.q()), dq = vec12(st.dq());
    if (!est) {
      est.emplace(nominal, s, q, dq, dt);
    } else {
      if (st.seq() != last_seq + 1) gaps += st.seq() - last_seq - 1;
      if (est->step(q, dq, vec12(st.tau_applied())) != uvms::observer::NdoStatus::kOk) {
        ++rejected;
        rt.health().rejected_samples = rejected;
      }
    }
    last_seq = st.seq();
    out.seq(st.seq());
    out.state_seq(st.seq());
    out.t_ns(st.t_ns());
    for (int i = 0; i < 12; ++i) out.tau_c()[static_cast<std::size_t>(i)] = est->estimate()(i);
    estimates.write(out);
    if (st.seq() % kCheckEvery == 0) {  // after the write: off the controller's path
      const auto c = est->check(q, dq);
      min_margin22 = std::min(min_margin22, c.margin22);
      max_discrete = std::max(max_discrete, c.discrete);
      condition_failures += c.ok() ? 0 : 1;
    }
    rt.health().set_progress(st.t_ns(), st.seq());
    last_wall_ns.store(wall_now(), std::memory_order_release);
    steps.fetch_add(1, std::memory_order_release);
  };
  std::optional<ud::Reader<uvms::State>> states;
  states.emplace(rt.participant(), ud::topics::kState, on_state,
                 ud::topics::kState.reader_all_profile);
  rt.health().set_state(uvms::NODE_RUNNING, "waiting for uvms/state");

  // The main thread only judges liveness: no state within dds.liveness_timeout_s after the
  // first one => health degraded until states flow again.
  const auto timeout_ns = seconds(s.dds.liveness_timeout_s).count();
  bool degraded = false;
  while (!rt.wait_for_stop(50ms)) {
    const std::int64_t last = last_wall_ns.load(std::memory_order_acquire);
    if (last == 0) continue;
    const bool silent = wall_now() - last > timeout_ns;
    if (silent && !degraded) {
      rt.health().set_state(uvms::NODE_DEGRADED, "no uvms/state within the liveness timeout");
    } else if (!silent && degraded) {
      rt.health().set_state(uvms::NODE_RUNNING);
    }
    degraded = silent;
  }
  states.reset();  // no callback runs after this

  auto& m = rt.metrics();
  const std::uint64_t n = steps.load();
  m["observer"]["steps"] = n;
  m["observer"]["rejected_states"] = rejected;
  m["observer"]["state_gaps"] = gaps;
  m["observer"]["condition22_margin_min"] = n ? min_margin22 : 0.0;
  m["observer"]["discrete_dt_lambda_max"] = max_discrete;
  m["observer"]["condition_failures"] = condition_failures;
  if (est) {
    const auto& l = est->bandwidth_limit();
    m["observer"]["bandwidth"] = std::vector<double>(l.lambda.data(), l.lambda.data() + 12);
    m["observer"]["bandwidth_feasible"] = l.feasible;
  }
  estimates.wait_for_acknowledgments(1s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return ud::run_node(argc, argv,
                      {.name = "observer",
                       .about = "uvms-observer: nonlinear disturbance observer (uvms/state -> "
                                "uvms/estimate)"},
                      run);
}

// The step protocol shared by the harness and the nodes (lockstep/): its rules as properties.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include "config/loader.hpp"
#include "controller/gains.hpp"
#include "lockstep/gains.hpp"
#include "lockstep/protocol.hpp"
#include "lockstep/snapshot.hpp"
#include "model/params_io.hpp"
#include "model/uncertainty.hpp"
#include "optimizer/solver.hpp"
#include "tests/support/test_support.hpp"

namespace ul = uvms::lockstep;
using uvms::control::GainSet;
using uvms::model::Vec12;

namespace {

uvms::config::Scenario grasp(const std::vector<std::string>& sets = {}) {
  return uvms::config::load_scenario(uvms::testing::source_dir() / "deploy/scenarios/grasp.yaml",
                                     sets);
}

GainSet gains(std::uint64_t period, std::uint32_t instance, double cost, bool feasible = true) {
  GainSet g;
  g.period = period;
  g.instance = instance;
  g.cost = cost;
  g.feasible = feasible;
  g.state_seq = period * 100;
  g.seq = period * 10 + instance + 1;
  return g;
}

}  // namespace

TEST(Schedule, EverySwitchHasItsSolveStepAndNoneReachesTheLastState) {
  const auto s = grasp({"duration_s=2", "gains.delay_steps=30"});
  const auto g = ul::gains_schedule(s);
  const std::uint64_t n_steps = ul::run_steps(s);
  ASSERT_EQ(n_steps, 2000u);
  EXPECT_EQ(g.last_step, n_steps);
  std::set<std::uint64_t> solved, switched;
  for (std::uint64_t k = 0; k <= n_steps; ++k) {
    if (g.is_solve_step(k)) solved.insert(g.period_of_solve_step(k));
    if (const auto n = g.period_switching_at(k)) {
      switched.insert(*n);
      EXPECT_EQ(k, *n * g.period_steps + g.delay_steps);
      EXPECT_LT(k, n_steps) << "the last state is never answered";
    }
  }
  EXPECT_EQ(solved, switched);
  EXPECT_FALSE(solved.empty());
}

TEST(GainsBook, SelectsTheFeasibleSetWithTheLowestCostThenInstance) {
  ul::GainsBook book(3);
  book.add(gains(4, 0, 2.0));
  book.add(gains(4, 1, 1.0, false));  // cheaper but infeasible
  EXPECT_FALSE(book.complete(4));
  book.add(gains(4, 2, 2.0));
  EXPECT_TRUE(book.complete(4));
  auto g = book.select_period(4);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->instance, 0u) << "equal cost: the lower instance";
  book.add(gains(4, 2, std::numeric_limits<double>::quiet_NaN()));  // replaces instance 2's
  EXPECT_EQ(book.count(4), 3);
  EXPECT_EQ(book.select_period(4)->instance, 0u);
  ul::GainsBook none(1);
  none.add(gains(1, 0, 1.0, false));
  EXPECT_FALSE(none.select_period(1)) << "nothing feasible: the gains in use stay";
  book.add(gains(5, 1, 9.0));
  book.forget_before(5);
  EXPECT_EQ(book.count(4), 0);
  EXPECT_EQ(book.count(5), 1);
  // Realtime: the newest state_seq first, whatever its cost; then the book is empty.
  book.add(gains(3, 0, 0.1));
  const auto newest = book.take_newest();
  ASSERT_TRUE(newest);
  EXPECT_EQ(newest->period, 5u);
  EXPECT_TRUE(book.empty());
}

TEST(Migration, TheOtherInstancesOfThePreviousPeriodInInstanceOrder) {
  const auto s = grasp();
  const auto truth = uvms::model::load_model_params(s);
  const uvms::model::Model nominal(uvms::model::nominal_params(truth, s));
  uvms::opt::GainsSolver solver(nominal, s, 1);
  ul::GainsBook book(3);
  const auto base = uvms::control::default_gains(s.gains, s.hinf);
  for (std::uint32_t i : {2u, 0u, 1u}) {
    GainSet g = base;
    g.period = 6;
    g.instance = i;
    g.p *= 1.0 + 0.1 * i;  // tell them apart
    book.add(g);
  }
  EXPECT_EQ(ul::migrants_available(book, 7, 1), 2);
  EXPECT_EQ(ul::migrants_available(book, 8, 1), 0);
  EXPECT_TRUE(ul::migrants(book, 0, 1, solver.evaluator()).empty());
  const auto m = ul::migrants(book, 7, 1, solver.evaluator());
  ASSERT_EQ(m.size(), 2u);
  GainSet g0 = base, g2 = base;
  g0.p *= 1.0;
  g2.p *= 1.2;
  EXPECT_EQ(m[0], solver.evaluator().encode(g0));
  EXPECT_EQ(m[1], solver.evaluator().encode(g2));
}

TEST(Estimates, StateKUsesEstimateKMinusOneAndNonFiniteIsMissing) {
  ul::EstimateBook book;
  EXPECT_EQ(book.for_state(0), nullptr);
  for (std::uint64_t k = 0; k < 200; ++k) book.put(k, Vec12::Constant(static_cast<double>(k)));
  ASSERT_NE(book.for_state(150), nullptr);
  EXPECT_EQ((*book.for_state(150))(0), 149.0);
  EXPECT_EQ(book.for_state(201), nullptr) << "estimate 200 has not come";
  EXPECT_EQ(book.find(100), nullptr) << "older than the slots kept";
  Vec12 bad = Vec12::Constant(1.0);
  bad(7) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(book.put(200, bad));
  EXPECT_EQ(book.for_state(201), nullptr);
  EXPECT_EQ(book.rejected(), 1u);
  bad(7) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(book.put(199, bad)) << "a bad sample never overwrites a good one";
  EXPECT_EQ((*book.for_state(200))(0), 199.0);
}

TEST(Estimates, RealtimeFallsBackToTheNewestOlderOneWithinItsAge) {
  ul::EstimateBook book;
  EXPECT_FALSE(book.for_state_realtime(0, 10).late);
  book.put(90, Vec12::Constant(90.0));
  book.put(95, Vec12::Constant(95.0));
  auto p = book.for_state_realtime(96, 10);
  EXPECT_FALSE(p.late);
  ASSERT_NE(p.tau_c, nullptr);
  EXPECT_EQ((*p.tau_c)(0), 95.0);
  p = book.for_state_realtime(99, 10);  // 98 missing: 95 is 4 states back
  EXPECT_TRUE(p.late);
  ASSERT_NE(p.tau_c, nullptr);
  EXPECT_EQ((*p.tau_c)(0), 95.0);
  p = book.for_state_realtime(110, 10);  // 95 is 15 back: too old
  EXPECT_TRUE(p.late);
  EXPECT_EQ(p.tau_c, nullptr);
  p = book.for_state_realtime(99, 1000);  // the age allows it, the window still bounds it
  EXPECT_NE(p.tau_c, nullptr);
}

TEST(Commands, LockstepMatchAndRealtimeStaleness) {
  EXPECT_EQ(ul::match_command(4, 5), ul::CommandMatch::kStale);
  EXPECT_EQ(ul::match_command(5, 5), ul::CommandMatch::kAnswer);
  EXPECT_EQ(ul::match_command(6, 5), ul::CommandMatch::kFuture);
  ul::RealtimeCommands rt(3);
  EXPECT_TRUE(rt.stale_at(0)) << "no command yet: safe command";
  EXPECT_TRUE(rt.offer(10));
  EXPECT_FALSE(rt.offer(9)) << "older than the newest";
  EXPECT_TRUE(rt.offer(10)) << "the same state again is not older";
  EXPECT_FALSE(rt.stale_at(13));
  EXPECT_TRUE(rt.stale_at(14));
}

TEST(Commands, StatusSaysWhatTheCommandLacked) {
  uvms::control::LawOutput out;
  out.valid = true;
  out.saturated = true;
  auto c = ul::command_status(out, true, true, 5);
  EXPECT_TRUE(c.saturated && c.no_estimate && c.degraded && !c.invalid);
  c = ul::command_status(out, true, true, 0);
  EXPECT_FALSE(c.no_estimate) << "state 0 has no estimate by design";
  c = ul::command_status(out, false, true, 5);
  EXPECT_FALSE(c.no_estimate) << "the law takes no estimate";
  out.valid = false;
  EXPECT_TRUE(ul::command_status(out, true, false, 5).invalid);
}

// The safe command: an invalid command is never applied; a non-finite torque is refused and
// the previous command stays (plant::Plant::apply).
TEST(Commands, AnInvalidCommandGetsTheSafeCommand) {
  const auto s = grasp();
  const auto params = uvms::model::load_model_params(s);
  const uvms::model::Model truth(params), nominal(uvms::model::nominal_params(params, s));
  const auto options = uvms::plant::plant_options(s);
  uvms::plant::Plant plant(truth, nominal, options, uvms::plant::Disturbance::none(options.dt_ns),
                           uvms::plant::initial_state(s.initial));
  Vec12 tau = Vec12::Constant(3.0);
  EXPECT_EQ(ul::apply_command(plant, tau, true), ul::Applied::kCommand);
  EXPECT_EQ(plant.tau_commanded(), tau);
  plant.step();
  Vec12 nan = tau;
  nan(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ul::apply_command(plant, nan, true), ul::Applied::kRejected);
  EXPECT_EQ(plant.last_valid_command(), tau);
  EXPECT_EQ(ul::apply_command(plant, tau, false), ul::Applied::kSafe);
  EXPECT_EQ(plant.tau_commanded(), plant.safe_command());
  EXPECT_TRUE(plant.safe_command().head<6>().isZero()) << "zero thrust";
  plant.step();
  EXPECT_EQ(plant.counters().safe_steps, 1u);
}

TEST(Snapshots, LockstepSolvesTheSolveStepsOnceWithAllThreeParts) {
  const auto s = grasp({"duration_s=3"});
  const auto schedule = ul::gains_schedule(s);
  ul::SnapshotAssembler a(s, schedule, true);
  const Vec12 one = Vec12::Ones();
  EXPECT_FALSE(a.wanted(1));
  EXPECT_TRUE(a.wanted(schedule.period_steps));
  const std::uint64_t k = schedule.period_steps;
  a.add_state(k, 7, one, 2 * one);
  a.add_reference(k, 3 * one, 4 * one, 5 * one);
  EXPECT_FALSE(a.take()) << "no estimate yet";
  a.add_state(k + 1, 8, one, one);  // not a solve step: ignored
  a.add_estimate(k, 6 * one);
  const auto snap = a.take();
  ASSERT_TRUE(snap);
  EXPECT_EQ(snap->state_seq, k);
  EXPECT_EQ(snap->t_ns, 7);
  EXPECT_EQ(snap->dq, 2 * one);
  EXPECT_EQ(snap->ddq_d, 5 * one);
  EXPECT_EQ(snap->tau_c, 6 * one);
  EXPECT_EQ(snap->law, s.controller.law);
  a.solved(k);
  EXPECT_FALSE(a.wanted(k)) << "solved once";
  EXPECT_FALSE(a.wanted(0));
  EXPECT_TRUE(a.wanted(2 * k));
}

TEST(Snapshots, RealtimeTakesTheNewestCompleteAndDropsTheOlder) {
  const auto s = grasp();
  ul::SnapshotAssembler a(s, ul::gains_schedule(s), false);
  const Vec12 one = Vec12::Ones();
  for (std::uint64_t k : {3u, 5u, 8u}) {
    a.add_state(k, static_cast<std::int64_t>(k), one, one);
    a.add_reference(k, one, one, one);
    if (k != 8) a.add_estimate(k, one);  // 8 incomplete
  }
  auto snap = a.take();
  ASSERT_TRUE(snap);
  EXPECT_EQ(snap->state_seq, 5u);
  EXPECT_FALSE(a.take()) << "3 was dropped with 5 and 8 is incomplete";
  a.add_estimate(8, one);
  snap = a.take();
  ASSERT_TRUE(snap);
  EXPECT_EQ(snap->state_seq, 8u);
}

// The observer's side: the first state starts it at zero, a switch outside the bounds changes
// nothing, and it steps exactly as the Estimator it wraps.
TEST(ObserverStep, StartsAtZeroRefusesOutOfBoundsBandwidthsAndStepsAsTheEstimator) {
  const auto s = grasp();
  const auto params = uvms::model::load_model_params(s);
  const uvms::model::Model nominal(uvms::model::nominal_params(params, s));
  const double dt = s.plant.dt_s;
  ul::ObserverStep obs(nominal, s, dt);
  EXPECT_FALSE(obs.started());
  const Vec12 q0 = Vec12::Constant(0.1), dq0 = Vec12::Constant(0.01);
  EXPECT_TRUE(obs.on_state(q0, dq0, Vec12::Zero()).started);
  EXPECT_TRUE(obs.estimator().estimate().isZero());
  uvms::observer::Estimator ref(nominal, s, q0, dq0, dt,
                                uvms::plant::noise_levels(s).sigma_dq);
  GainSet wild = uvms::control::default_gains(s.gains, s.hinf);
  wild.lambda *= 1e6;
  const Vec12 tau = Vec12::LinSpaced(-5.0, 5.0);
  const auto r = obs.on_state(q0 + 1e-3 * Vec12::Ones(), dq0, tau, &wild);
  EXPECT_TRUE(r.switch_refused);
  EXPECT_FALSE(r.switched);
  ref.step(q0 + 1e-3 * Vec12::Ones(), dq0, tau);
  EXPECT_EQ(obs.estimator().estimate(), ref.estimate());
  EXPECT_FALSE(obs.estimator().estimate().isZero());
}

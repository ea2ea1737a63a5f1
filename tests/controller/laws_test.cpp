// Control laws: gain handling, the default H-infinity design, and the computed-torque loop
// on the plant against the exact sampled response of e'' = -P e - V e'.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <unsupported/Eigen/MatrixFunctions>

#include "config/scenario.hpp"
#include "controller/gains.hpp"
#include "controller/laws.hpp"
#include "controller/riccati.hpp"
#include "model/params_io.hpp"
#include "plant/plant.hpp"
#include "tests/support/malloc_counter.hpp"
#include "tests/support/test_support.hpp"

namespace uc = uvms::control;
namespace um = uvms::model;
using um::Vec12;

namespace {

um::ModelParams shipped() {
  return um::load_model_params(uvms::testing::source_dir() / "model/uvms_params.yaml");
}

Vec12 grasp_q() {
  Vec12 q = Vec12::Zero();
  q(7) = -M_PI / 4;
  q(8) = -M_PI / 4;
  return q;
}

}  // namespace

TEST(Gains, FeedbackIsWTimesXInverse) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  uc::GainSet g;
  for (int i = 0; i < 12; ++i) {
    g.x11(i) = 1 + std::abs(u(rng));
    g.x22(i) = 1 + std::abs(u(rng));
    g.x12(i) = 0.5 * u(rng);
    g.w1(i) = 10 * u(rng);
    g.w2(i) = 10 * u(rng);
  }
  ASSERT_TRUE(uc::derive_feedback(g));
  for (int i = 0; i < 12; ++i) {
    Eigen::Matrix2d X;
    X << g.x11(i), g.x12(i), g.x12(i), g.x22(i);
    const Eigen::RowVector2d K = Eigen::RowVector2d(g.w1(i), g.w2(i)) * X.inverse();
    EXPECT_NEAR(g.K(i, 0), K(0), 1e-12 * (1 + std::abs(K(0))));
    EXPECT_NEAR(g.K(i, 1), K(1), 1e-12 * (1 + std::abs(K(1))));
  }
  g.x12(3) = 5;  // det < 0
  const auto K_before = g.K;
  EXPECT_FALSE(uc::derive_feedback(g));
  EXPECT_EQ(g.K, K_before);
}

TEST(Gains, ValidationRejectsNonFiniteOutOfBoundsAndNonSpd) {
  const uvms::config::GainsSection bounds;
  const uc::GainSet ok = uc::default_gains(bounds, {});
  EXPECT_FALSE(uc::check_gains(ok, bounds).has_value());
  auto bad = ok;
  bad.v(2) = std::nan("");
  EXPECT_EQ(uc::check_gains(bad, bounds).value(), "a value is not finite");
  bad = ok;
  bad.p(0) = 0;
  EXPECT_EQ(uc::check_gains(bad, bounds).value(), "p of DOF 0 is outside its bounds");
  bad = ok;
  bad.x12(5) = 100;
  EXPECT_EQ(uc::check_gains(bad, bounds).value(), "X of DOF 5 is not positive definite");
  bad = ok;
  bad.w1(1) = 1e6;
  EXPECT_EQ(uc::check_gains(bad, bounds).value(), "W of DOF 1 is outside its bounds");
}

// The default set is the weighted Riccati design at gamma_factor x gamma*: its K equals the
// design's, and an independent frequency sweep of the weighted closed loop w -> z finds a norm
// below the design level and above gamma* (a wrong K, weight or level fails one of the three).
TEST(Gains, DefaultsAreTheRiccatiDesignAndAchieveTheirLevel) {
  using uvms::config::HinfPreset;
  for (const HinfPreset preset : {HinfPreset::kDefault, HinfPreset::kUnit}) {
    SCOPED_TRACE(std::string(uvms::config::enum_name(preset)));
    const uvms::config::GainsSection c;
    uvms::config::HinfSection h;
    h.weights = preset;
    const uc::GainSet g = uc::default_gains(c, h);
    const uc::DofWeights w = uc::dof_weights(h);
    for (int i = 0; i < 12; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const uc::HinfResult d = uc::kleinman_design(c.p[k], c.v[k], c.gamma_factor, w[k]);
      ASSERT_TRUE(d.feasible);
      EXPECT_NEAR(g.K(i, 0), d.K(0), 1e-9 * (1 + std::abs(d.K(0))));
      EXPECT_NEAR(g.K(i, 1), d.K(1), 1e-9 * (1 + std::abs(d.K(1))));
      Eigen::Matrix2d A = uc::error_model_a(c.p[k], c.v[k]);
      A.row(1) += Eigen::RowVector2d(g.K(i, 0), g.K(i, 1));
      EXPECT_LT(uc::spectral_abscissa(A), 0.0);
      const double norm = uc::closed_loop_hinf_norm(
          c.p[k], c.v[k], Eigen::RowVector2d(g.K(i, 0), g.K(i, 1)), w[k]);
      const double gs = uc::gamma_star(c.p[k], c.v[k], w[k]);
      EXPECT_LT(norm, c.gamma_factor * gs * (1 + 1e-9));
      EXPECT_GT(norm, gs * (1 - 1e-9));
    }
  }
}

TEST(Laws, TrackingErrorWrapsYaw) {
  Vec12 q = Vec12::Zero(), qd = Vec12::Zero();
  q(5) = 3.1;
  qd(5) = -3.1;
  EXPECT_NEAR(uc::tracking_error(q, qd)(5), 6.2 - 2 * M_PI, 1e-12);
}

TEST(Laws, NonFiniteInputGivesZeroThrustAndInvalid) {
  const um::Model m(shipped());
  uc::ControlLaw law(m, uvms::config::ControlLaw::kCtc, {}, {});
  law.set_gains(uc::default_gains({}, {}));
  uc::LawInput in;
  in.q = grasp_q();
  in.q_d = in.q;
  in.dq(3) = std::numeric_limits<double>::infinity();
  const auto& out = law.compute(in, 1e-3);
  EXPECT_FALSE(out.valid);
  EXPECT_TRUE(out.tau_body.isZero());
}

// The 1 kHz path: after construction, no law allocates in compute() (the PID's first call
// initialises its history, so it is in the counted calls too).
TEST(Laws, EveryLawComputesWithoutAllocating) {
  if (!UVMS_TEST_COUNT_MALLOC) GTEST_SKIP() << "allocation counting needs glibc without sanitizers";
  const um::Model m(shipped());
  using L = uvms::config::ControlLaw;
  for (const L law_id : {L::kProposed, L::kCtcNdo, L::kCtcHinf, L::kCtc, L::kSmc, L::kPid,
                         L::kHinfKleinman}) {
    SCOPED_TRACE(std::string(uvms::config::enum_name(law_id)));
    uc::ControlLaw law(m, law_id, {}, {});
    law.set_gains(uc::default_gains({}, {}));
    uc::LawInput in;
    in.q = grasp_q();
    in.q_d = in.q;
    in.q_d(2) += 0.01;
    in.dq(7) = 0.1;
    in.tau_c.setConstant(1.0);
    in.have_estimate = true;
    double sink = 0;
    g_allocs = 0;
    g_count_allocs = true;
    for (int k = 0; k < 100; ++k) {
      in.q_d(0) = 1e-4 * k;
      sink += law.compute(in, 1e-3).tau_body(2);
    }
    g_count_allocs = false;
    EXPECT_EQ(g_allocs.load(), 0);
    EXPECT_TRUE(std::isfinite(sink));
  }
  // The counter is live: an allocation while counting is seen.
  g_allocs = 0;
  g_count_allocs = true;
  auto* p = new std::vector<double>(100);
  g_count_allocs = false;
  delete p;
  EXPECT_GE(g_allocs.load(), 1);
}

TEST(Laws, SaturatesToEq39AndFlagsIt) {
  const um::Model m(shipped());
  uc::ControlLaw law(m, uvms::config::ControlLaw::kCtc, {}, {});
  law.set_gains(uc::default_gains({}, {}));
  uc::LawInput in;
  in.q = grasp_q();
  in.q_d = in.q;
  in.q_d(2) += 5.0;  // 5 m heave error: far beyond 2000 N
  const auto& out = law.compute(in, 1e-3);
  EXPECT_TRUE(out.valid);
  EXPECT_TRUE(out.saturated);
  EXPECT_GT(std::abs(out.tau_body_unsat(2)), 2000.0);
  for (int i = 0; i < 12; ++i) EXPECT_LE(std::abs(out.tau_body(i)), i < 6 ? 2000.0 : 500.0);
}

namespace {

// Runs the ctc law (nominal = truth, no disturbance) on the plant from an initial error e0
// about a constant reference and returns max_k |e_k - e_zoh,k| / |e0| over 2 s, e_zoh the
// exact sampled (zero-order-hold) response of e'' = -P e - V e' per DOF.
double ctc_deviation(double dt, const um::Terms& terms) {
  const um::Model m(shipped());
  uvms::plant::PlantOptions po;
  po.dt_ns = static_cast<std::int64_t>(std::llround(dt * 1e9));
  po.terms = terms;
  po.compute_truth = false;
  const Vec12 qd = grasp_q();
  Vec12 e0;
  e0 << 0.02, -0.015, 0.01, 0.004, -0.003, 0.01, 0.01, -0.008, 0.006, 0.01, -0.01, 0.012;
  uvms::plant::InitialState init;
  init.p = (qd + e0).head<3>();
  init.quat = um::quaternion_from_euler((qd + e0).segment<3>(3));
  init.q_m = (qd + e0).tail<6>();
  uvms::plant::Plant plant(m, m, po, uvms::plant::Disturbance::none(po.dt_ns), init);
  uvms::config::PlantSection ps;
  uc::ControlLaw law(m, uvms::config::ControlLaw::kCtc, {}, ps, terms);
  // Slow gains (a 2 cm surge error at the defaults' p = 225 would need 25 kN): the property
  // under test does not depend on them, only saturation must stay off.
  uvms::config::GainsSection gs;
  gs.p = {1, 1, 1, 1, 1, 1, 4, 4, 4, 4, 4, 4};
  gs.v = {2, 2, 2, 2, 2, 2, 4, 4, 4, 4, 4, 4};
  const uc::GainSet g = uc::default_gains(gs, {});
  law.set_gains(g);
  // Per-DOF exact discretisation of x' = [0 1; 0 0] x + [0; 1] a, a = -p e - v de held.
  Eigen::Matrix2d Ad;
  Ad << 1, dt, 0, 1;
  const Eigen::Vector2d Bd(0.5 * dt * dt, dt);
  std::array<Eigen::Vector2d, 12> x;
  for (int i = 0; i < 12; ++i) x[static_cast<std::size_t>(i)] = Eigen::Vector2d(e0(i), 0.0);
  double worst = 0;
  const int steps = static_cast<int>(std::lround(2.0 / dt));
  uc::LawInput in;
  in.q_d = qd;
  for (int k = 0; k < steps; ++k) {
    in.q = plant.state().q;
    in.dq = plant.state().dq;
    const Vec12 e = uc::tracking_error(in.q, qd);
    for (int i = 0; i < 12; ++i) {
      worst = std::max(worst, std::abs(e(i) - x[static_cast<std::size_t>(i)](0)) / e0.norm());
    }
    const auto& out = law.compute(in, dt);
    EXPECT_FALSE(out.saturated);
    plant.apply(out.tau_body);
    plant.step();
    for (int i = 0; i < 12; ++i) {
      auto& xi = x[static_cast<std::size_t>(i)];
      const double a = -g.p(i) * xi(0) - g.v(i) * xi(1);
      xi = Ad * xi + Bd * a;
    }
  }
  return worst;
}

}  // namespace

TEST(Laws, ComputedTorqueFollowsTheExactSampledResponseWithoutModelTerms) {
  const double dev = ctc_deviation(1e-3, um::Terms{false, false, false, false});
  EXPECT_LT(dev, 1e-5) << "max deviation relative to |e0|";
}

TEST(Laws, ComputedTorqueDeviationHalvesWhenTheStepHalvesWithModelTerms) {
  const double d1 = ctc_deviation(2e-3, um::Terms{});
  const double d2 = ctc_deviation(1e-3, um::Terms{});
  EXPECT_LT(d2, 0.5 * d1 * 1.05) << "dt 2 ms: " << d1 << ", dt 1 ms: " << d2;
  EXPECT_GT(d1, 0.0);
}

#define EIGEN_RUNTIME_NO_MALLOC  // must precede every Eigen include (allocation test)
// Tests of the H-infinity Riccati solver (controller/riccati.hpp), against DESIGN.md sections 6
// and 7 and reference/optimizers-hinf-ndo.md section 3. Expected values come from the closed
// form of gamma* (checked here against a brute-force sweep), the checks printed in the
// reference notes (computed there by integrating the Riccati ODE), residuals and eigenvalues
// computed independently in this file, and the Hamiltonian route as an independent solver.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <iostream>
#include <random>
#include <vector>

#include "controller/riccati.hpp"

// ---------------------------------------------------------------------------------------------
// Allocation counter. Eigen's EIGEN_RUNTIME_NO_MALLOC check only lives in code compiled with
// that macro (this file, not riccati.cpp) and is an eigen_assert, i.e. a no-op under NDEBUG
// (Release). So the allocation test also interposes the C allocator of this executable (glibc)
// and counts every heap allocation made by anyone while counting is on.
#include "tests/support/malloc_counter.hpp"

namespace {

using namespace uvms::control;
using Mat2 = Eigen::Matrix2d;
using Vec2 = Eigen::Vector2d;
using Row2 = Eigen::RowVector2d;

const Vec2 kB(0.0, 1.0);

/// The 100 seeded (p, v, r) of the acceptance tests: p in [0.1, 400], v in [0.1, 100]
/// log-uniform, r uniform in (0.01, 1).
struct Case {
  double p, v, r;
};
std::vector<Case> seeded_cases(int n = 100, unsigned seed = 0x51cca7u) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto log_uniform = [&](double lo, double hi) {
    return std::exp(std::log(lo) + u01(rng) * (std::log(hi) - std::log(lo)));
  };
  std::vector<Case> cases;
  for (int i = 0; i < n; ++i) {
    const double p = log_uniform(0.1, 400.0);
    const double v = log_uniform(0.1, 100.0);
    const double r = 0.01 + 0.99 * u01(rng);
    cases.push_back({p, v, r});
  }
  return cases;
}

/// F(s) of the closed form, evaluated directly.
double F_of_s(double p, double v, double s) { return (1.0 + s) / ((p - s) * (p - s) + v * v * s); }

/// Brute-force max over s >= 0 of F: dense log grid, then a dense grid around the best point.
double brute_force_F(double p, double v) {
  double best = F_of_s(p, v, 0.0), best_s = 0.0;
  const int n = 200000;
  const double lo = std::log(1e-8), hi = std::log(1e8);
  const double step = (hi - lo) / (n - 1);
  for (int i = 0; i < n; ++i) {
    const double s = std::exp(lo + i * step);
    const double f = F_of_s(p, v, s);
    if (f > best) {
      best = f;
      best_s = s;
    }
  }
  if (best_s > 0.0) {
    const double a = best_s * std::exp(-2.0 * step), b = best_s * std::exp(2.0 * step);
    for (int i = 0; i <= 20000; ++i) best = std::max(best, F_of_s(p, v, a + (b - a) * i / 20000.0));
  }
  return best;
}

/// Relative Riccati residual computed here, independently of the library:
/// ||A'P + PA + P G P + CtC|| / (||A'P + PA|| + ||P G P|| + ||CtC||).
double independent_residual(const Mat2& A, const Vec2& B1, const Vec2& B2, const Mat2& CtC,
                            double gamma, const Mat2& P) {
  const Mat2 G = B1 * B1.transpose() / (gamma * gamma) - B2 * B2.transpose();
  const Mat2 lin = A.transpose() * P + P * A;
  const Mat2 quad = P * G * P;
  return (lin + quad + CtC).norm() / (lin.norm() + quad.norm() + CtC.norm());
}

double max_real_eigenvalue(const Mat2& M) {
  return Eigen::EigenSolver<Mat2>(M).eigenvalues().real().maxCoeff();
}

double min_eigenvalue(const Mat2& S) {
  return Eigen::SelfAdjointEigenSolver<Mat2>(S).eigenvalues()(0);
}

// ---------------------------------------------------------------------------------------------
// gamma*

TEST(GammaStar, ReferenceChecks) {
  EXPECT_NEAR(gamma_star(1.0, 2.0), 0.7071, 1e-4);
  EXPECT_NEAR(gamma_star(4.0, 4.0), 0.2774, 1e-4);
  EXPECT_NEAR(gamma_star(4.0, 4.0), 1.0 / std::sqrt(13.0), 1e-12);  // s* = 2, F = 1/12
  // v^2 >= p^2 + 2p: peak at s = 0, gamma* = 1 / sqrt(1 + p^2).
  EXPECT_NEAR(gamma_star(3.0, 10.0), 1.0 / std::sqrt(10.0), 1e-12);
  // A not Hurwitz: the infimum 1.
  EXPECT_EQ(gamma_star(0.0, 1.0), 1.0);
  EXPECT_EQ(gamma_star(1.0, 0.0), 1.0);
  EXPECT_TRUE(std::isnan(gamma_star(std::nan(""), 1.0)));
}

TEST(GammaStar, MatchesBruteForceSweep) {
  std::mt19937_64 rng(0x9a77a5u);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  double worst = 0.0;
  for (int i = 0; i < 60; ++i) {
    const double p = std::exp(std::log(0.1) + u01(rng) * std::log(4000.0));
    const double v = std::exp(std::log(0.1) + u01(rng) * std::log(1000.0));
    const double F = brute_force_F(p, v);
    const double g_brute = std::sqrt(F / (1.0 + F));
    const double g = gamma_star(p, v);
    EXPECT_NEAR(g, g_brute, 1e-7 * g_brute) << "p=" << p << " v=" << v;
    // The closed form is the maximum: no grid point may exceed it.
    EXPECT_LE(g_brute, g * (1.0 + 1e-12)) << "p=" << p << " v=" << v;
    EXPECT_NEAR(open_loop_hinf_norm_sq(p, v), F, 1e-7 * F);
    worst = std::max(worst, std::abs(g - g_brute) / g_brute);
  }
  std::cout << "[gamma*] worst relative difference to brute force: " << worst << "\n";
}

// The sweep, on the open loop (sI - A)^-1 b whose squared norm is the closed-form F.
TEST(HinfNormSweep, MatchesClosedFormOnOpenLoop) {
  for (const Case& c : seeded_cases(40, 0xabcdu)) {
    Eigen::Matrix<double, 3, 2> C = Eigen::Matrix<double, 3, 2>::Zero();
    C.topRows<2>().setIdentity();
    double peak = 0.0;
    const double norm = hinf_norm_sweep(error_model_a(c.p, c.v), kB, C, Eigen::Vector3d::Zero(),
                                        SweepOptions{}, &peak);
    const double expected = std::sqrt(open_loop_hinf_norm_sq(c.p, c.v));
    EXPECT_NEAR(norm, expected, 1e-9 * expected) << "p=" << c.p << " v=" << c.v;
    const double s_star = std::max(0.0, std::sqrt((c.p + 1) * (c.p + 1) - c.v * c.v) - 1.0);
    EXPECT_NEAR(peak, std::sqrt(s_star), 1e-3 * (1.0 + std::sqrt(s_star)));
  }
  // Not Hurwitz: +inf.
  Eigen::Matrix<double, 3, 2> C = Eigen::Matrix<double, 3, 2>::Zero();
  C.topRows<2>().setIdentity();
  EXPECT_TRUE(
      std::isinf(hinf_norm_sweep(error_model_a(-1.0, 1.0), kB, C, Eigen::Vector3d::Zero())));
  // Feedthrough only at infinity: ||D||.
  Eigen::Vector3d D(0.0, 0.0, 3.0);
  EXPECT_NEAR(
      hinf_norm_sweep(error_model_a(100.0, 100.0), kB, Eigen::Matrix<double, 3, 2>::Zero(), D), 3.0,
      1e-12);
}

TEST(SpectralAbscissa, MatchesEigenSolver) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    Mat2 M;
    M << n01(rng), n01(rng), n01(rng), n01(rng);
    M *= std::exp(3.0 * n01(rng));
    EXPECT_NEAR(spectral_abscissa(M), max_real_eigenvalue(M), 1e-12 * M.norm());
  }
}

// ---------------------------------------------------------------------------------------------
// Lanzon recursion on the per-DOF problem

TEST(LanzonRiccati, FeasibleAboveGammaStar) {
  int max_outer = 0, max_inner = 0;
  double sum_outer = 0.0, worst_residual = 0.0, worst_margin = 1.0;
  for (const Case& c : seeded_cases()) {
    const double gs = gamma_star(c.p, c.v);
    const double gamma = gs * (1.0 + c.r);
    const HinfResult res = solve_hinf_riccati(c.p, c.v, gamma);
    SCOPED_TRACE(::testing::Message() << "p=" << c.p << " v=" << c.v << " gamma=" << gamma
                                      << " gamma*=" << gs << " status=" << to_string(res.status));
    ASSERT_TRUE(res.feasible);
    EXPECT_EQ(res.status, RiccatiStatus::kConverged);
    EXPECT_EQ(res.gamma, gamma);
    const Mat2 A = error_model_a(c.p, c.v);
    const Mat2& P = res.P;
    ASSERT_TRUE(P.allFinite());
    // Riccati equation, independently evaluated.
    const double residual = independent_residual(A, kB, kB, Mat2::Identity(), gamma, P);
    EXPECT_LT(residual, 1e-9);
    EXPECT_LT(res.relative_residual, 1e-9);
    worst_residual = std::max(worst_residual, residual);
    // Symmetric PSD.
    EXPECT_LE(std::abs(P(0, 1) - P(1, 0)), 1e-14 * P.norm());
    EXPECT_GE(min_eigenvalue(P), 0.0);
    // Gain and stability (nominal and worst-case loops).
    EXPECT_TRUE(res.K.isApprox(-kB.transpose() * P, 1e-15));
    const Mat2 A_cl = A + kB * res.K;
    EXPECT_LT(max_real_eigenvalue(A_cl), 0.0);
    EXPECT_NEAR(res.closed_loop_abscissa, max_real_eigenvalue(A_cl), 1e-9 * A_cl.norm());
    const Mat2 A_worst = A + (kB * kB.transpose() * (1.0 / (gamma * gamma) - 1.0)) * P;
    EXPECT_LT(max_real_eigenvalue(A_worst), 0.0);
    // The design meets its bound, and no design beats gamma*.
    const double norm = closed_loop_hinf_norm(c.p, c.v, res.K);
    EXPECT_LT(norm, gamma);
    EXPECT_GT(norm, gs - 1e-6);
    worst_margin = std::min(worst_margin, (gamma - norm) / gamma);
    max_outer = std::max(max_outer, res.iterations);
    max_inner = std::max(max_inner, res.inner_iterations);
    sum_outer += res.iterations;
  }
  std::cout << "[lanzon] outer iterations mean " << sum_outer / 100 << " max " << max_outer
            << ", Lyapunov solves max " << max_inner << ", worst residual " << worst_residual
            << ", smallest (gamma - norm)/gamma " << worst_margin << "\n";
}

TEST(LanzonRiccati, InfeasibleBelowGammaStar) {
  for (const Case& c : seeded_cases()) {
    const double gamma = 0.9 * gamma_star(c.p, c.v);
    const HinfResult res = solve_hinf_riccati(c.p, c.v, gamma);
    EXPECT_FALSE(res.feasible) << "p=" << c.p << " v=" << c.v
                               << " status=" << to_string(res.status);
    EXPECT_NE(res.status, RiccatiStatus::kConverged);
    const HinfResult ham = solve_hinf_hamiltonian(c.p, c.v, gamma);
    EXPECT_FALSE(ham.feasible) << "p=" << c.p << " v=" << c.v;
  }
}

// Reference notes: p = 1, v = 2: gamma = 0.72 feasible with closed-loop norm 0.712, 0.70
// infeasible; p = 4, v = 4: the gamma = 0.5 design gives 0.2797.
TEST(LanzonRiccati, ReferenceNoteDesigns) {
  const HinfResult a = solve_hinf_riccati(1.0, 2.0, 0.72);
  ASSERT_TRUE(a.feasible);
  EXPECT_NEAR(closed_loop_hinf_norm(1.0, 2.0, a.K), 0.712, 5e-4);
  EXPECT_FALSE(solve_hinf_riccati(1.0, 2.0, 0.70).feasible);
  EXPECT_FALSE(solve_hinf_hamiltonian(1.0, 2.0, 0.70).feasible);
  const HinfResult b = solve_hinf_riccati(4.0, 4.0, 0.5);
  ASSERT_TRUE(b.feasible);
  EXPECT_NEAR(closed_loop_hinf_norm(4.0, 4.0, b.K), 0.2797, 5e-4);
  // A Hurwitz: K stays bounded as gamma -> gamma* (p = 1, v = 2: K -> [-1, -1]).
  const HinfResult c = solve_hinf_riccati(1.0, 2.0, gamma_star(1.0, 2.0) * (1.0 + 1e-8));
  ASSERT_TRUE(c.feasible);
  EXPECT_NEAR(c.K(0), -1.0, 1e-3);
  EXPECT_NEAR(c.K(1), -1.0, 1e-3);
}

// Near the boundary convergence slows (linear rate) but still reaches the tolerance.
TEST(LanzonRiccati, CloseToGammaStar) {
  for (const Case& c : seeded_cases(30, 0x77u)) {
    const double gs = gamma_star(c.p, c.v);
    for (double r : {1e-3, 1e-5}) {
      const HinfResult res = solve_hinf_riccati(c.p, c.v, gs * (1.0 + r));
      ASSERT_TRUE(res.feasible) << "p=" << c.p << " v=" << c.v << " r=" << r << " "
                                << to_string(res.status);
      EXPECT_LT(res.relative_residual, 1e-10);
      EXPECT_LT(closed_loop_hinf_norm(c.p, c.v, res.K), gs * (1.0 + r));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Cross-check with the Hamiltonian route

TEST(HamiltonianRiccati, AgreesWithLanzon) {
  int both = 0;
  double worst = 0.0;
  for (const Case& c : seeded_cases()) {
    const double gamma = gamma_star(c.p, c.v) * (1.0 + c.r);
    const HinfResult lan = solve_hinf_riccati(c.p, c.v, gamma);
    const HinfResult ham = solve_hinf_hamiltonian(c.p, c.v, gamma);
    EXPECT_TRUE(ham.feasible) << "p=" << c.p << " v=" << c.v << " " << to_string(ham.status);
    if (!lan.feasible || !ham.feasible) continue;
    ++both;
    const double rel = (lan.P - ham.P).norm() / lan.P.norm();
    EXPECT_LT(rel, 1e-8) << "p=" << c.p << " v=" << c.v;
    worst = std::max(worst, rel);
  }
  EXPECT_EQ(both, 100);
  std::cout << "[hamiltonian] worst relative P difference to Lanzon: " << worst << "\n";
}

// General form: random (possibly unstable) A, B1 != B2, C'C of rank 2 or 1, gamma both sides of
// 1. Lanzon (pole-placement start when A_k is not Hurwitz) and the Hamiltonian must agree on
// feasibility and on P.
TEST(HamiltonianRiccati, GeneralFormAgreesWithLanzon) {
  std::mt19937_64 rng(0x6e6e);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int feasible = 0, infeasible = 0;
  for (int i = 0; i < 300; ++i) {
    Mat2 A;
    A << n01(rng), n01(rng), n01(rng), n01(rng);
    const Vec2 B1(n01(rng), n01(rng)), B2(n01(rng), n01(rng));
    Mat2 C;
    C << n01(rng), n01(rng), n01(rng), n01(rng);
    if (i % 3 == 0) C.row(1).setZero();  // rank-1 weight
    const Mat2 CtC = C.transpose() * C;
    const double gamma = std::exp(std::log(0.05) + u01(rng) * std::log(200.0));
    const HinfResult lan = solve_hinf_riccati(A, B1, B2, CtC, gamma);
    const HinfResult ham = solve_hinf_hamiltonian(A, B1, B2, CtC, gamma);
    // Skip pairs within round-off of the boundary or of uncontrollability.
    Mat2 ctrb;
    ctrb << B2, A * B2;
    if (std::abs(ctrb.determinant()) < 1e-3 * B2.squaredNorm() * (1.0 + A.norm())) continue;
    if (lan.feasible != ham.feasible) {
      // Only acceptable right at the boundary: check gamma 1 % either side gives agreement.
      const bool lo = solve_hinf_hamiltonian(A, B1, B2, CtC, 0.99 * gamma).feasible;
      const bool hi = solve_hinf_hamiltonian(A, B1, B2, CtC, 1.01 * gamma).feasible;
      EXPECT_NE(lo, hi) << "case " << i << ": lanzon " << to_string(lan.status) << ", hamiltonian "
                        << to_string(ham.status);
      continue;
    }
    if (!lan.feasible) {
      ++infeasible;
      continue;
    }
    ++feasible;
    EXPECT_LT((lan.P - ham.P).norm() / std::max(lan.P.norm(), 1e-300), 1e-8) << "case " << i;
    EXPECT_LT(independent_residual(A, B1, B2, CtC, gamma, lan.P), 1e-9) << "case " << i;
    EXPECT_GE(min_eigenvalue(lan.P), -1e-12 * lan.P.norm()) << "case " << i;
    const Mat2 G = B1 * B1.transpose() / (gamma * gamma) - B2 * B2.transpose();
    EXPECT_LT(max_real_eigenvalue(A + G * lan.P), 0.0) << "case " << i;
  }
  EXPECT_GT(feasible, 50);
  EXPECT_GT(infeasible, 10);
  std::cout << "[general] feasible " << feasible << ", infeasible " << infeasible << "\n";
}

TEST(LanzonRiccati, BadInputIsReportedNotThrown) {
  EXPECT_EQ(solve_hinf_riccati(1.0, 1.0, 0.0).status, RiccatiStatus::kBadInput);
  EXPECT_EQ(solve_hinf_riccati(1.0, 1.0, -1.0).status, RiccatiStatus::kBadInput);
  EXPECT_EQ(solve_hinf_riccati(std::nan(""), 1.0, 0.9).status, RiccatiStatus::kBadInput);
  Mat2 indefinite;
  indefinite << 1.0, 0.0, 0.0, -1.0;
  EXPECT_EQ(solve_hinf_riccati(error_model_a(1, 1), kB, kB, indefinite, 0.9).status,
            RiccatiStatus::kBadInput);
  EXPECT_FALSE(solve_hinf_hamiltonian(1.0, 1.0, 0.0).feasible);
}

// ---------------------------------------------------------------------------------------------
// The conventional design and the optimiser's seed

/// Largest eigenvalue of Phi of DESIGN.md section 7 and the smallest gamma of LMI (19) for (X, W).
struct LmiCheck {
  double phi_max_eigenvalue;
  double gamma_min;
};
LmiCheck lmi_check(double p, double v, const Mat2& X, const Row2& W) {
  const Mat2 A = error_model_a(p, v);
  Eigen::Matrix<double, 3, 2> C1 = Eigen::Matrix<double, 3, 2>::Zero();
  C1.topRows<2>().setIdentity();
  const Eigen::Vector3d D12(0.0, 0.0, 1.0);
  const Eigen::Matrix<double, 3, 2> S = C1 * X + D12 * W;
  Eigen::Matrix<double, 5, 5> Phi;
  Phi.topLeftCorner<2, 2>() = A * X + X * A.transpose() + kB * W + W.transpose() * kB.transpose();
  Phi.topRightCorner<2, 3>() = S.transpose();
  Phi.bottomLeftCorner<3, 2>() = S;
  Phi.bottomRightCorner<3, 3>() = -Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 5, 1> beta = Eigen::Matrix<double, 5, 1>::Zero();
  beta.head<2>() = kB;
  const double lmax =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>>(Phi).eigenvalues().maxCoeff();
  const double g2 = beta.dot((-Phi).ldlt().solve(beta));
  return {lmax, std::sqrt(g2)};
}

TEST(KleinmanDesign, GammaFactorAndLmiVariables) {
  for (const Case& c : seeded_cases(50, 0xd35u)) {
    const double gs = gamma_star(c.p, c.v);
    const HinfResult d = kleinman_design(c.p, c.v);
    SCOPED_TRACE(::testing::Message() << "p=" << c.p << " v=" << c.v);
    ASSERT_TRUE(d.feasible);
    EXPECT_NEAR(d.gamma, kDefaultGammaFactor * gs, 1e-15);
    EXPECT_TRUE((d.X * d.P).isApprox(Mat2::Identity(), 1e-9));
    EXPECT_TRUE(d.W.isApprox(d.K * d.X, 1e-12));
    EXPECT_LT(closed_loop_hinf_norm(c.p, c.v, d.K), d.gamma);
    // The seed is strictly inside the LMI: Phi < 0, and the LMI holds at the design gamma.
    const LmiSeed seed = lmi_feasible_seed(d);
    ASSERT_TRUE(seed.valid);
    EXPECT_TRUE(seed.X.isApprox((1.0 - kSeedShrink) * d.P.inverse(), 1e-12));
    EXPECT_TRUE(seed.W.isApprox(d.K * seed.X, 1e-12));
    EXPECT_TRUE((seed.W * seed.X.inverse()).isApprox(d.K, 1e-9));  // K = W X^-1 unchanged
    const LmiCheck inside = lmi_check(c.p, c.v, seed.X, seed.W);
    EXPECT_LT(inside.phi_max_eigenvalue, 0.0);
    EXPECT_LE(inside.gamma_min, d.gamma * (1.0 + 1e-9));
    // The exact Riccati point sits on the boundary: Phi singular (largest eigenvalue ~ 0).
    const LmiCheck boundary = lmi_check(c.p, c.v, d.X, d.W);
    EXPECT_NEAR(boundary.phi_max_eigenvalue, 0.0, 1e-9 * (1.0 + d.X.norm() * d.X.norm()));
  }
  // An infeasible design gives no seed.
  EXPECT_FALSE(kleinman_design(1.0, 2.0, 0.9).feasible);
  EXPECT_FALSE(lmi_feasible_seed(kleinman_design(1.0, 2.0, 0.9)).valid);
}

// ---------------------------------------------------------------------------------------------
// Weighted output z = [c_e e; c_de de; rho u] (DESIGN.md section 10.1)

/// Seeded weights over a wide range: c_e in [0.1, 3000], c_de in [0.01, 30], rho in [0.1, 10].
HinfWeights random_weights(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto log_uniform = [&](double lo, double hi) {
    return std::exp(std::log(lo) + u01(rng) * (std::log(hi) - std::log(lo)));
  };
  return HinfWeights{.c_e = log_uniform(0.1, 3000.0), .c_de = log_uniform(0.01, 30.0),
                     .rho = log_uniform(0.1, 10.0)};
}

/// a(s) of the weighted open loop, evaluated directly; and its brute-force supremum over s >= 0
/// with the argmax.
double weighted_a(double p, double v, const HinfWeights& w, double s) {
  return (w.c_e * w.c_e + w.c_de * w.c_de * s) / ((p - s) * (p - s) + v * v * s);
}
double brute_force_weighted_F(double p, double v, const HinfWeights& w, double* argmax) {
  double best = weighted_a(p, v, w, 0.0), best_s = 0.0;
  const int n = 100000;
  const double lo = std::log(1e-8), hi = std::log(1e8);
  const double step = (hi - lo) / (n - 1);
  for (int i = 0; i < n; ++i) {
    const double s = std::exp(lo + i * step);
    const double f = weighted_a(p, v, w, s);
    if (f > best) {
      best = f;
      best_s = s;
    }
  }
  if (best_s > 0.0) {
    const double a = best_s * std::exp(-2.0 * step), b = best_s * std::exp(2.0 * step);
    for (int i = 0; i <= 20000; ++i) {
      const double s = a + (b - a) * i / 20000.0;
      const double f = weighted_a(p, v, w, s);
      if (f > best) {
        best = f;
        best_s = s;
      }
    }
  }
  *argmax = best_s;
  return best;
}

TEST(WeightedGammaStar, UnitWeightsAreThePapersLiteralForm) {
  for (const auto& c : seeded_cases(50)) {
    EXPECT_NEAR(gamma_star(c.p, c.v, HinfWeights{}), gamma_star(c.p, c.v),
                1e-12 * gamma_star(c.p, c.v));
  }
}

TEST(WeightedGammaStar, PeakAndLevelMatchABruteForceSweep) {
  std::mt19937_64 rng(0x3e1a);
  for (const auto& c : seeded_cases(60, 0x77u)) {
    const HinfWeights w = random_weights(rng);
    double s_bf = 0.0, s_cf = 0.0;
    const double f_bf = brute_force_weighted_F(c.p, c.v, w, &s_bf);
    const double f_cf = weighted_open_loop_norm_sq(c.p, c.v, w, &s_cf);
    EXPECT_NEAR(f_cf, f_bf, 1e-7 * f_bf) << c.p << " " << c.v;
    EXPECT_GE(f_cf, f_bf * (1 - 1e-12));  // the closed form is the supremum, not a grid point
    if (s_bf > 0.0) {
      EXPECT_NEAR(s_cf, s_bf, 1e-3 * s_bf + 1e-9) << c.p << " " << c.v;
    }
    const double g = gamma_star(c.p, c.v, w);
    EXPECT_LT(g, w.rho);
    EXPECT_NEAR(g * g, w.rho * w.rho * f_bf / (w.rho * w.rho + f_bf), 1e-7 * g * g);
  }
}

TEST(WeightedGammaStar, IsTheHamiltonianBisectionLevel) {
  // The smallest gamma for which the Hamiltonian route finds a stabilising P >= 0, by bisection,
  // independently of the closed form of F.
  std::mt19937_64 rng(0x9a11);
  for (const auto& c : seeded_cases(25, 0x123u)) {
    const HinfWeights w = random_weights(rng);
    const double g = gamma_star(c.p, c.v, w);
    double lo = 1e-3 * g, hi = 1e3 * w.rho;
    ASSERT_TRUE(solve_hinf_hamiltonian(c.p, c.v, hi, w).feasible);
    for (int it = 0; it < 80; ++it) {
      const double mid = std::sqrt(lo * hi);
      (solve_hinf_hamiltonian(c.p, c.v, mid, w).feasible ? hi : lo) = mid;
    }
    EXPECT_NEAR(hi, g, 2e-4 * g) << "p " << c.p << " v " << c.v << " c_e " << w.c_e << " c_de "
                                 << w.c_de << " rho " << w.rho;
  }
}

TEST(WeightedRiccati, ClosedFormMatchesLanzonAndHamiltonianOnBothSigns) {
  // Levels above and below rho (kappa of either sign): the closed form, the iterative route and
  // the Hamiltonian route agree, the residual computed here vanishes and P is stabilising.
  std::mt19937_64 rng(0x5eed);
  std::uniform_real_distribution<double> factor(1.01, 4.0);
  int below = 0, above = 0;
  for (const auto& c : seeded_cases(100, 0x4242u)) {
    const HinfWeights w = random_weights(rng);
    const double gamma = factor(rng) * gamma_star(c.p, c.v, w);
    (gamma < w.rho ? below : above) += 1;
    const HinfResult cf = riccati_closed_form(c.p, c.v, gamma, w);
    ASSERT_TRUE(cf.feasible) << to_string(cf.status);
    const Mat2 A = error_model_a(c.p, c.v);
    Mat2 CtC = Mat2::Zero();
    CtC(0, 0) = w.c_e * w.c_e;
    CtC(1, 1) = w.c_de * w.c_de;
    EXPECT_LT(independent_residual(A, kB, kB / w.rho, CtC, gamma, cf.P), 1e-10);
    const double kappa = 1 / (gamma * gamma) - 1 / (w.rho * w.rho);
    EXPECT_LT(max_real_eigenvalue(A + kappa * kB * kB.transpose() * cf.P), 0.0);
    EXPECT_GT(min_eigenvalue(cf.P), 0.0);
    EXPECT_LT((cf.K - (-kB.transpose() * cf.P / (w.rho * w.rho))).norm(), 1e-12 * cf.K.norm());
    const HinfResult it = solve_hinf_riccati(c.p, c.v, gamma, w);
    const HinfResult ham = solve_hinf_hamiltonian(c.p, c.v, gamma, w);
    if (it.feasible) {
      EXPECT_LT((it.P - cf.P).norm(), 1e-6 * cf.P.norm()) << c.p << " " << c.v;
      EXPECT_LT((it.K - cf.K).norm(), 1e-6 * cf.K.norm());
    }
    ASSERT_TRUE(ham.feasible) << to_string(ham.status);
    EXPECT_LT((ham.P - cf.P).norm(), 1e-6 * cf.P.norm()) << c.p << " " << c.v;
    EXPECT_LT((ham.K - cf.K).norm(), 1e-6 * cf.K.norm());
    // The design meets its level: the closed loop's weighted norm (sweep) is below gamma.
    EXPECT_LE(closed_loop_hinf_norm(c.p, c.v, cf.K, w), gamma * (1 + 1e-6));
  }
  EXPECT_GT(below, 10);
  EXPECT_GT(above, 10);
}

TEST(WeightedRiccati, IterativeRouteConvergesAtTheDefaultWeights) {
  const HinfWeights w{.c_e = 1000.0, .c_de = 1.0, .rho = 1.0};
  for (const double f : {1.01, 1.05, 2.0, 5.0}) {
    const double gamma = f * gamma_star(225.0, 30.0, w);
    const HinfResult it = solve_hinf_riccati(225.0, 30.0, gamma, w);
    const HinfResult cf = riccati_closed_form(225.0, 30.0, gamma, w);
    ASSERT_TRUE(it.feasible) << f << ": " << to_string(it.status);
    EXPECT_LT((it.P - cf.P).norm(), 1e-8 * cf.P.norm()) << f;
  }
  // The worked point of DESIGN.md 10.1: K ~ [-1860, -59] at (225, 30), gamma = 1.05 gamma*.
  const HinfResult d = kleinman_design(225.0, 30.0, 1.05, w);
  EXPECT_NEAR(d.K(0), -1860.3, 0.5);
  EXPECT_NEAR(d.K(1), -59.27, 0.05);
}

TEST(WeightedRiccati, ClosedFormIsInfeasibleAtAndBelowGammaStar) {
  std::mt19937_64 rng(0xbad);
  for (const auto& c : seeded_cases(40, 0x99u)) {
    const HinfWeights w = random_weights(rng);
    const double g = gamma_star(c.p, c.v, w);
    EXPECT_FALSE(riccati_closed_form(c.p, c.v, 0.999 * g, w).feasible) << c.p << " " << c.v;
    EXPECT_FALSE(riccati_closed_form(c.p, c.v, 0.5 * g, w).feasible);
  }
  EXPECT_EQ(riccati_closed_form(1.0, 1.0, std::nan(""), HinfWeights{}).status,
            RiccatiStatus::kBadInput);
  EXPECT_EQ(riccati_closed_form(1.0, 1.0, 1.0, HinfWeights{.rho = 0.0}).status,
            RiccatiStatus::kBadInput);
}

// ---------------------------------------------------------------------------------------------
// No heap allocation

TEST(RiccatiAllocation, SolversDoNotAllocate) {
  // Warm-up (static initialisation, lazy symbol binding).
  volatile double sink = 0.0;
  auto run_all = [&sink]() {
    sink = sink + solve_hinf_riccati(4.0, 4.0, 0.3).P(0, 0);
    sink = sink + solve_hinf_riccati(4.0, 4.0, 0.2).P(0, 0);  // infeasible path
    sink = sink +
           solve_hinf_riccati(error_model_a(-1.0, 0.5), kB, Vec2(0.3, 1.0), Mat2::Identity(), 2.0)
               .P(0, 0);
    sink = sink + solve_hinf_hamiltonian(4.0, 4.0, 0.3).P(0, 0);
    sink = sink + solve_hinf_hamiltonian(4.0, 4.0, 0.2).P(0, 0);
    const HinfResult d = kleinman_design(10.0, 3.0);
    sink = sink + lmi_feasible_seed(d).X(0, 0);
    sink = sink + closed_loop_hinf_norm(10.0, 3.0, d.K, SweepOptions{.points = 500});
    sink = sink + gamma_star(10.0, 3.0);
    const HinfWeights w{.c_e = 1000.0, .c_de = 1.0, .rho = 1.0};
    sink = sink + riccati_closed_form(225.0, 30.0, 0.99, w).P(0, 0);
    sink = sink + solve_hinf_riccati(225.0, 30.0, 0.99, w).P(0, 0);
    sink = sink + gamma_star(225.0, 30.0, w);
  };
  run_all();
  g_allocs.store(0);
  Eigen::internal::set_is_malloc_allowed(false);
  g_count_allocs.store(true);
  run_all();
  g_count_allocs.store(false);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(g_allocs.load(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

// The counter itself must see an allocation, or the test above could not fail.
TEST(RiccatiAllocation, CounterSeesAllocations) {
  if (!UVMS_TEST_COUNT_MALLOC) GTEST_SKIP() << "allocator interposition unavailable here";
  g_allocs.store(0);
  g_count_allocs.store(true);
  {
    std::vector<double> v(16, 1.0);
    EXPECT_EQ(v.size(), 16u);
    Eigen::MatrixXd m = Eigen::MatrixXd::Ones(3, 3);
    EXPECT_EQ(m.sum(), 9.0);
  }
  g_count_allocs.store(false);
  EXPECT_GE(g_allocs.load(), 2);
}

}  // namespace

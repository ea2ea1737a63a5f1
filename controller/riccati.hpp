#pragma once
// H-infinity state-feedback Riccati solver of the controller library (DESIGN.md sections 6, 7;
// reference/optimizers-hinf-ndo.md section 3).
//
// Per DOF the closed-loop error model is e'' = -p e - v e' + u + w, x = [e; de] (m or rad, and
// per second), A = [0 1; -p -v], B1 = B2 = b = [0; 1], performance output sigma = [x; u] with
// C1 = [I2; 0], D12 = [0; 0; 1] (D12' C1 = 0, D12' D12 = 1, so C1' C1 = I2). The H-infinity
// state-feedback Riccati equation (DGKF 1989, full information) is
//   F(P) = A' P + P A + P (B1 B1' / gamma^2 - B2 B2') P + C1' C1 = 0,
// with the stabilising solution P >= 0 (A + (B1 B1' / gamma^2 - B2 B2') P Hurwitz) and the gain
// K = -B2' P, u = K x. Here gamma < 1, so the quadratic term has the bounded-real sign and plain
// Kleinman (LQ) iteration does not apply: solve_hinf_riccati uses the recursive method of Lanzon,
// Feng, Anderson, Rotkowitz (IEEE TAC 53(10), 2008) with Kleinman/Newton iterations for each LQ
// sub-problem; solve_hinf_hamiltonian is the cross-check by the stable invariant subspace of the
// Hamiltonian. Units: p in 1/s^2, v in 1/s, gamma dimensionless (an L2 gain), P in s (entries
// scale with the state units), K = [K_e (1/s^2), K_de (1/s)].
//
// Everything is fixed-size Eigen; no function here allocates on the heap or throws: failures are
// reported in HinfResult::status (the optimiser calls the solver in its inner loop).

#include <Eigen/Core>
#include <cmath>

namespace uvms::control {

/// Why a solve ended. Only kConverged comes with feasible = true.
enum class RiccatiStatus {
  kConverged,         ///< stabilising P >= 0 found, residual below tolerance
  kBadInput,          ///< non-finite input, gamma <= 0 or C'C not symmetric PSD
  kNotConverged,      ///< iteration limit reached with the residual above tolerance
  kSubproblemFailed,  ///< Lanzon: no stabilising solution of an LQ sub-problem found
  kDiverged,          ///< Lanzon: ||X_k|| grew without bound (typical of gamma < gamma*)
  kImaginaryAxis,     ///< Hamiltonian: eigenvalue on (or within tolerance of) the imaginary axis
  kSingularBasis,     ///< Hamiltonian: X1 of the stable subspace [X1; X2] singular
  kNotStabilising,    ///< final P does not make A + (B1 B1'/gamma^2 - B2 B2') P Hurwitz
  kNotPsd,            ///< final P not symmetric positive semidefinite
};

/// Human-readable name of a status (static storage).
const char* to_string(RiccatiStatus status);

/// Result of an H-infinity Riccati solve (any route) or of kleinman_design. When feasible is
/// false, P and K hold the last iterate (diagnostics only; not a valid design).
struct HinfResult {
  Eigen::Matrix2d P = Eigen::Matrix2d::Zero();  ///< stabilising Riccati solution (s), symmetric
  Eigen::RowVector2d K = Eigen::RowVector2d::Zero();  ///< gain u = K x, K = -B2' P
  /// LMI variables of DESIGN.md section 7: X = P^-1 and W = K X (zero unless P is positive
  /// definite). The exact point lies on the boundary of LMI (19); see lmi_feasible_seed.
  Eigen::Matrix2d X = Eigen::Matrix2d::Zero();
  Eigen::RowVector2d W = Eigen::RowVector2d::Zero();
  double gamma = 0.0;     ///< the gamma this result was solved for
  bool feasible = false;  ///< true iff status == kConverged
  RiccatiStatus status = RiccatiStatus::kBadInput;
  int iterations = 0;        ///< Lanzon outer steps (Hamiltonian route: 0)
  int inner_iterations = 0;  ///< total Kleinman/Newton Lyapunov solves (Hamiltonian: 0)
  /// ||F(P)||_F / (||C'C||_F + ||A'P + P A||_F) at the returned P (F as above).
  double relative_residual = 0.0;
  /// Spectral abscissa (largest real part of the eigenvalues, 1/s) of the nominal closed loop
  /// A + B2 K (u = K x, w = 0). Negative = stable.
  double closed_loop_abscissa = 0.0;
  /// Spectral abscissa (1/s) of A + (B1 B1'/gamma^2 - B2 B2') P, the loop under u = K x and the
  /// worst-case disturbance w = B1' P x / gamma^2; negative iff P is the stabilising solution.
  double worst_case_abscissa = 0.0;
};

/// Iteration controls of solve_hinf_riccati (defaults are what the design and the optimiser use).
struct RiccatiOptions {
  double tolerance = 1e-12;  ///< stop when relative_residual < tolerance
  /// Accept a result whose residual stalled at round-off above `tolerance` but below this.
  double accept_tolerance = 1e-10;
  int max_outer = 200;             ///< Lanzon steps
  int max_inner = 60;              ///< Kleinman/Newton steps per LQ sub-problem
  double divergence_ratio = 1e10;  ///< kDiverged when ||X_k|| > ratio * max(||X_1||, tiny)
};

/// gamma*(p, v): the infimum of the achievable closed-loop H-infinity norm w -> sigma for one DOF,
/// exact closed form gamma*^2 = F / (1 + F), F = max_{s >= 0} (1 + s) / ((p - s)^2 + v^2 s)
/// (the squared H-infinity norm of (sI - A)^-1 b), peak at s* = max(0, sqrt((p+1)^2 - v^2) - 1).
/// Returns 1 if p <= 0 or v <= 0 (A not Hurwitz: gamma* = 1, an infimum not attained) and NaN
/// for non-finite input. Dimensionless.
double gamma_star(double p, double v);

/// F(p, v) of gamma_star: squared H-infinity norm of (sI - A)^-1 b (the u = 0 law's gamma^2 is
/// F / (1 + F) = gamma*^2). +inf if p <= 0 or v <= 0.
double open_loop_hinf_norm_sq(double p, double v);

/// Per-DOF matrices: A = [0 1; -p -v] (p in 1/s^2, v in 1/s).
Eigen::Matrix2d error_model_a(double p, double v);

/// H-infinity Riccati by the recursive method of Lanzon et al. (2008), general 2-state form:
/// A'P + PA + P (B1 B1'/gamma^2 - B2 B2') P + CtC = 0, K = -B2' P. Needs (A, B2) controllable
/// for the initial stabilising gains (pole placement) and CtC symmetric PSD. Allocation-free.
HinfResult solve_hinf_riccati(const Eigen::Matrix2d& A, const Eigen::Vector2d& B1,
                              const Eigen::Vector2d& B2, const Eigen::Matrix2d& CtC, double gamma,
                              const RiccatiOptions& options = {});

/// Per-DOF form: A = error_model_a(p, v), B1 = B2 = [0; 1], CtC = I2.
HinfResult solve_hinf_riccati(double p, double v, double gamma, const RiccatiOptions& options = {});

/// Cross-check: P = X2 X1^-1 from the stable invariant subspace [X1; X2] of the Hamiltonian
/// H = [A, B1 B1'/gamma^2 - B2 B2'; -CtC, -A'] (complex Schur form, reordered by Givens swaps so
/// that the stable eigenvalues come first). Same result struct; allocation-free.
HinfResult solve_hinf_hamiltonian(const Eigen::Matrix2d& A, const Eigen::Vector2d& B1,
                                  const Eigen::Vector2d& B2, const Eigen::Matrix2d& CtC,
                                  double gamma);

/// Per-DOF form of solve_hinf_hamiltonian.
HinfResult solve_hinf_hamiltonian(double p, double v, double gamma);

/// Frequency grid of hinf_norm_sweep.
struct SweepOptions {
  int points = 4000;       ///< log-spaced grid points (plus omega = 0)
  double omega_min = 0.0;  ///< rad/s; <= 0: 1e-4 times the smallest eigenvalue modulus of A_cl
  double omega_max = 0.0;  ///< rad/s; <= 0: 1e4 times the largest eigenvalue modulus of A_cl
};

/// H-infinity norm of x' = A_cl x + B w, sigma = C x + D w (single input, so the largest singular
/// value of G(jw) is the Euclidean norm of the 3-vector C (jw I - A_cl)^-1 B + D): a dense
/// logarithmic sweep plus omega = 0 and infinity (||D||), then golden-section refinement around
/// every local maximum of the grid. Returns +inf if A_cl is not Hurwitz. `peak_omega`, if given,
/// receives the frequency of the peak (rad/s; +inf if the supremum is at infinity).
double hinf_norm_sweep(const Eigen::Matrix2d& A_cl, const Eigen::Vector2d& B,
                       const Eigen::Matrix<double, 3, 2>& C, const Eigen::Vector3d& D,
                       const SweepOptions& options = {}, double* peak_omega = nullptr);

/// H-infinity norm (sweep) of the per-DOF closed loop w -> sigma = [x; u] under u = K x:
/// A_cl = A + b K, B = b, C = [I2; K], D = 0.
double closed_loop_hinf_norm(double p, double v, const Eigen::RowVector2d& K,
                             const SweepOptions& options = {});

/// Spectral abscissa (largest real part of the eigenvalues, 1/s) of a real 2x2 matrix.
double spectral_abscissa(const Eigen::Matrix2d& M);

/// Weights of the per-DOF performance output z = [c_e e; c_de de; rho u] (DESIGN.md section
/// 10.1): C1 = [diag(c_e, c_de); 0], D12 = [0; 0; rho], so C1'C1 = diag(c_e^2, c_de^2),
/// D12'C1 = 0 and D12'D12 = rho^2. Units: c_e in 1/s^2 (times e in m or rad gives an
/// acceleration, like u), c_de in 1/s, rho dimensionless. The unit weights {1, 1, 1} are the
/// paper's literal C1 = I, D12 = I (sections 6 and 7 above).
struct HinfWeights {
  double c_e = 1.0;
  double c_de = 1.0;
  double rho = 1.0;
  bool operator==(const HinfWeights&) const = default;
};

namespace detail {
/// The arithmetic of weighted_open_loop_norm_sq and riccati_closed_form without their input
/// checks and diagnostics, shared with the optimiser's evaluation (its inner loop) so that the
/// formulas exist once. ce2 = c_e^2, cde2 = c_de^2; p, v > 0.
inline double weighted_peak_norm_sq(double p, double v, double ce2, double cde2, double* peak_s) {
  // Stationary points of a(s): c_de^2 s^2 + 2 c_e^2 s - k0 = 0, k0 = c_de^2 p^2 + c_e^2 (2p - v^2).
  // k0 <= 0: both roots <= 0 and a falls on s >= 0 (peak at 0); else the positive root,
  // rationalised: s* = k0 / (c_e^2 + sqrt(c_e^4 + c_de^2 k0)).
  const double k0 = cde2 * p * p + ce2 * (2.0 * p - v * v);
  const double s = k0 > 0.0 ? k0 / (ce2 + std::sqrt(ce2 * ce2 + cde2 * k0)) : 0.0;
  *peak_s = s;
  return (ce2 + cde2 * s) / ((p - s) * (p - s) + v * v * s);
}
/// P = [a c; c d] of the closed form at kappa = 1/gamma^2 - 1/rho^2 and the two square roots
/// (the worst-case loop is [0 1; -root1 -root2]); false if a discriminant is <= 0.
inline bool closed_form_p(double p, double v, double kappa, double ce2, double cde2, double* a,
                          double* c, double* d, double* root1, double* root2) {
  const double disc1 = p * p - kappa * ce2;
  if (!(disc1 > 0.0)) return false;
  *root1 = std::sqrt(disc1);
  *c = ce2 / (p + *root1);
  const double m = 2.0 * *c + cde2;
  const double disc2 = v * v - kappa * m;
  if (!(disc2 > 0.0)) return false;
  *root2 = std::sqrt(disc2);
  *d = m / (v + *root2);
  *a = v * *c + p * *d - kappa * *c * *d;
  return true;
}
}  // namespace detail

/// F_w(p, v) = sup_w |C G0(jw)|^2 with G0 = 1 / (-w^2 + j v w + p), C = diag(c_e, c_de): the
/// squared H-infinity norm of w -> [c_e e; c_de de] with u = 0. Written in s = w^2,
/// a(s) = (c_e^2 + c_de^2 s) / ((p - s)^2 + v^2 s), with its peak at
/// s* = max(0, (-c_e^2 + sqrt(c_e^4 + c_de^4 p^2 - c_e^2 c_de^2 (v^2 - 2p))) / c_de^2)
/// (computed without cancellation; c_de = 0 allowed). +inf if p <= 0 or v <= 0, NaN for
/// non-finite input. `peak_s`, if given, receives s* (rad^2/s^2).
double weighted_open_loop_norm_sq(double p, double v, const HinfWeights& w,
                                  double* peak_s = nullptr);

/// Weighted gamma*(p, v): gamma*^2 = rho^2 F_w / (rho^2 + F_w) (DESIGN.md section 10.1; the
/// bounded real lemma on the Riccati equation below gives exactly 1/gamma*^2 = 1/F_w +
/// 1/rho^2). Always below rho. rho if p <= 0 or v <= 0; NaN for non-finite input.
double gamma_star(double p, double v, const HinfWeights& w);

/// Weighted per-DOF Riccati design: A'P + PA + kappa P b b' P + C1'C1 = 0 with
/// kappa = 1/gamma^2 - 1/rho^2 and K = -b'P / rho^2. kappa > 0 (gamma < rho) is the
/// bounded-real sign, kappa < 0 the LQ sign; the iterative route (Lanzon) handles both, with
/// B1 = b and B2 = b / rho. Same result struct as the unweighted form (K, X = P^-1, W = K X).
HinfResult solve_hinf_riccati(double p, double v, double gamma, const HinfWeights& w,
                              const RiccatiOptions& options = {});

/// Hamiltonian cross-check of the weighted per-DOF form.
HinfResult solve_hinf_hamiltonian(double p, double v, double gamma, const HinfWeights& w);

/// The exact closed form of the weighted per-DOF Riccati solution (no iteration, no
/// allocation, no Eigen solver): with P = [a c; c d],
///   c = (p - sqrt(p^2 - kappa c_e^2)) / kappa,
///   d = (v - sqrt(v^2 - kappa (2c + c_de^2))) / kappa,
///   a = v c + p d - kappa c d,  K = -[c, d] / rho^2,
/// each root taken in its rationalised form (c = c_e^2 / (p + sqrt(...)), likewise d), so
/// kappa -> 0 and kappa < 0 need no special case. The smaller roots are the stabilising
/// solution (A + kappa b b' P = [0 1; -(p - kappa c) -(v - kappa d)], both square roots > 0).
/// feasible = false (status kNotConverged / kNotPsd / kBadInput) when a discriminant is <= 0
/// (gamma <= gamma*), P is not positive definite, or the input is unusable. X and W are set
/// as in the iterative route; iterations = 0, relative_residual computed.
HinfResult riccati_closed_form(double p, double v, double gamma, const HinfWeights& w);

/// H-infinity norm (sweep) of the weighted per-DOF closed loop w -> z = [c_e e; c_de de; rho u]
/// under u = K x.
double closed_loop_hinf_norm(double p, double v, const Eigen::RowVector2d& K,
                             const HinfWeights& w, const SweepOptions& options = {});

/// Default gamma_factor of kleinman_design (DESIGN.md section 6: gamma = 1.05 gamma*).
inline constexpr double kDefaultGammaFactor = 1.05;

/// The conventional design of the `hinf_kleinman` law: gamma = gamma_factor * gamma*(p, v),
/// P and K from solve_hinf_riccati, X = P^-1, W = K X. gamma_factor must exceed 1 for a
/// feasible result.
HinfResult kleinman_design(double p, double v, double gamma_factor = kDefaultGammaFactor);
/// Weighted form: gamma = gamma_factor * gamma*(p, v, w), P and K by the closed form
/// (riccati_closed_form), which the tests check against the iterative and Hamiltonian routes.
HinfResult kleinman_design(double p, double v, double gamma_factor, const HinfWeights& w);

/// Default shrink of lmi_feasible_seed (DESIGN.md section 7).
inline constexpr double kSeedShrink = 1e-3;

/// The optimiser's feasible seed pulled inside the LMI (19) boundary.
struct LmiSeed {
  Eigen::Matrix2d X = Eigen::Matrix2d::Zero();        ///< (1 - shrink) P^-1, SPD
  Eigen::RowVector2d W = Eigen::RowVector2d::Zero();  ///< K X (same K as the design)
  bool valid = false;  ///< false if the design is infeasible or P is not positive definite
};

/// X = (1 - shrink) P^-1, W = K X from a feasible design: with W = K X the LMI's Phi block is
/// then strictly negative definite, where the exact Riccati point is singular.
LmiSeed lmi_feasible_seed(const HinfResult& design, double shrink = kSeedShrink);

}  // namespace uvms::control

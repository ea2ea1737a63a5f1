// H-infinity state-feedback Riccati solver (see riccati.hpp). Fixed-size Eigen only: nothing
// here allocates on the heap.

#include "controller/riccati.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

namespace uvms::control {

namespace {

using Mat2 = Eigen::Matrix2d;
using Vec2 = Eigen::Vector2d;
using Row2 = Eigen::RowVector2d;
using Mat4 = Eigen::Matrix4d;
using Complex = std::complex<double>;
using CMat4 = Eigen::Matrix<Complex, 4, 4>;
using CMat2 = Eigen::Matrix<Complex, 2, 2>;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();

/// Hurwitz test of a real 2x2 matrix (both eigenvalues in the open left half plane).
bool is_hurwitz(const Mat2& M) { return M.trace() < 0.0 && M.determinant() > 0.0; }

Mat2 symmetrised(const Mat2& M) { return 0.5 * (M + M.transpose()); }

/// Smallest eigenvalue of a symmetric 2x2 matrix.
double min_eigenvalue_sym(const Mat2& S) {
  const double half_trace = 0.5 * (S(0, 0) + S(1, 1));
  const double half_diff = 0.5 * (S(0, 0) - S(1, 1));
  return half_trace - std::hypot(half_diff, S(0, 1));
}

/// Solves the Lyapunov equation M' Z + Z M + Q = 0 for symmetric Z (Q symmetric): the Kronecker
/// form (I kron M' + M' kron I) vec Z = -vec Q restricted to the three distinct entries
/// [z11, z12, z22]. Returns false if the 3x3 system is singular (M has eigenvalues with
/// lambda_i + lambda_j = 0) or the solution is not finite.
bool solve_lyapunov(const Mat2& M, const Mat2& Q, Mat2& Z) {
  Eigen::Matrix3d L;
  L << 2.0 * M(0, 0), 2.0 * M(1, 0), 0.0,   //
      M(0, 1), M(0, 0) + M(1, 1), M(1, 0),  //
      0.0, 2.0 * M(0, 1), 2.0 * M(1, 1);
  const Eigen::Vector3d rhs(-Q(0, 0), -0.5 * (Q(0, 1) + Q(1, 0)), -Q(1, 1));
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(L);
  if (!lu.isInvertible()) return false;
  const Eigen::Vector3d z = lu.solve(rhs);
  if (!z.allFinite()) return false;
  Z << z(0), z(1), z(1), z(2);
  return true;
}

/// A gain L with M - B L Hurwitz (Ackermann pole placement, double pole at -a with a of the
/// scale of M). Returns false if (M, B) is numerically uncontrollable.
bool stabilising_gain(const Mat2& M, const Vec2& B, Row2& L) {
  Mat2 ctrb;
  ctrb.col(0) = B;
  ctrb.col(1) = M * B;
  const double scale = B.squaredNorm() * (M.norm() + 1.0);
  if (!(std::abs(ctrb.determinant()) > 1e-12 * scale)) return false;
  const double a = 1.0 + M.norm();
  const Mat2 phi = M * M + 2.0 * a * M + a * a * Mat2::Identity();
  L = Row2(0.0, 1.0) * ctrb.inverse() * phi;
  return L.allFinite() && is_hurwitz(M - B * L);
}

/// Stabilising solution Z of the LQ ARE M' Z + Z M - Z B B' Z + Q = 0 by Kleinman/Newton:
/// L_0 stabilising, (M - B L_j)' Z_j + Z_j (M - B L_j) + Q + L_j' L_j = 0, L_{j+1} = B' Z_j.
/// `count` is incremented per Lyapunov solve. Returns false if no stabilising gain is found,
/// a closed loop stops being Hurwitz or the iteration does not settle.
bool solve_lq_are(const Mat2& M, const Vec2& B, const Mat2& Q, int max_inner, Mat2& Z, int& count) {
  Row2 L = Row2::Zero();
  if (!is_hurwitz(M) && !stabilising_gain(M, B, L)) return false;
  Mat2 Z_prev = Mat2::Zero();
  double step_prev = kInf;
  for (int j = 0; j < max_inner; ++j) {
    const Mat2 Ac = M - B * L;
    if (!is_hurwitz(Ac)) return false;
    if (!solve_lyapunov(Ac, Q + L.transpose() * L, Z)) return false;
    ++count;
    Z = symmetrised(Z);
    L = B.transpose() * Z;
    if (j > 0) {
      const double step = (Z - Z_prev).norm();
      const double size = Z.norm();
      if (step <= 4.0 * kEps * size || step == 0.0) return true;
      // Round-off floor: the quadratic phase is over once the step stops shrinking.
      if (step <= 1e-8 * size && step >= step_prev) return true;
      step_prev = step;
    }
    Z_prev = Z;
  }
  return (Z - Z_prev).norm() <= 1e-10 * Z.norm();
}

/// F(X) = A' X + X A + X G X + CtC.
Mat2 riccati_lhs(const Mat2& A, const Mat2& G, const Mat2& CtC, const Mat2& X) {
  return A.transpose() * X + X * A + X * G * X + CtC;
}

double relative_residual(const Mat2& A, const Mat2& G, const Mat2& CtC, const Mat2& X) {
  const Mat2 lin = A.transpose() * X + X * A;
  const double num = (lin + X * G * X + CtC).norm();
  const double den = CtC.norm() + lin.norm();
  if (den > 0.0) return num / den;
  return num;
}

bool inputs_valid(const Mat2& A, const Vec2& B1, const Vec2& B2, const Mat2& CtC, double gamma) {
  if (!A.allFinite() || !B1.allFinite() || !B2.allFinite() || !CtC.allFinite()) return false;
  if (!std::isfinite(gamma) || !(gamma > 0.0)) return false;
  const double c = CtC.norm();
  if (std::abs(CtC(0, 1) - CtC(1, 0)) > 1e-12 * c) return false;
  return min_eigenvalue_sym(symmetrised(CtC)) >= -1e-12 * c;
}

/// Fills residual, abscissae, K, X, W and the final feasibility verdict for a candidate P.
void finish(const Mat2& A, const Vec2& B2, const Mat2& G, const Mat2& CtC, const Mat2& P,
            RiccatiStatus status, HinfResult& r) {
  r.P = P;
  r.K = -B2.transpose() * P;
  r.relative_residual = relative_residual(A, G, CtC, P);
  r.closed_loop_abscissa = spectral_abscissa(A + B2 * r.K);
  r.worst_case_abscissa = spectral_abscissa(A + G * P);
  r.status = status;
  if (status == RiccatiStatus::kConverged) {
    const double size = P.norm();
    if (!P.allFinite() || min_eigenvalue_sym(P) < -1e-10 * size) {
      r.status = RiccatiStatus::kNotPsd;
    } else if (!(r.worst_case_abscissa < 0.0) || !is_hurwitz(A + G * P)) {
      r.status = RiccatiStatus::kNotStabilising;
    }
  }
  r.feasible = r.status == RiccatiStatus::kConverged;
  r.X.setZero();
  r.W.setZero();
  if (r.feasible && min_eigenvalue_sym(P) > 0.0) {
    r.X = symmetrised(P.inverse());
    r.W = r.K * r.X;
  }
}

Mat2 quadratic_term(const Vec2& B1, const Vec2& B2, double gamma) {
  return B1 * B1.transpose() / (gamma * gamma) - B2 * B2.transpose();
}

/// b = B1 = B2 of the per-DOF model.
Vec2 unit_b() { return Vec2(0.0, 1.0); }

/// |G(jw)|^2 of the sweep.
double gain_sq(const Mat2& A, const Vec2& B, const Eigen::Matrix<double, 3, 2>& C,
               const Eigen::Vector3d& D, double omega) {
  const Complex jw(0.0, omega);
  const Complex m11 = jw - A(0, 0), m12 = -A(0, 1), m21 = -A(1, 0), m22 = jw - A(1, 1);
  const Complex det = m11 * m22 - m12 * m21;
  const Complex x1 = (m22 * B(0) - m12 * B(1)) / det;
  const Complex x2 = (-m21 * B(0) + m11 * B(1)) / det;
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) sum += std::norm(C(i, 0) * x1 + C(i, 1) * x2 + D(i));
  return sum;
}

}  // namespace

const char* to_string(RiccatiStatus status) {
  switch (status) {
    case RiccatiStatus::kConverged:
      return "converged";
    case RiccatiStatus::kBadInput:
      return "bad input";
    case RiccatiStatus::kNotConverged:
      return "not converged";
    case RiccatiStatus::kSubproblemFailed:
      return "LQ sub-problem failed";
    case RiccatiStatus::kDiverged:
      return "diverged";
    case RiccatiStatus::kImaginaryAxis:
      return "Hamiltonian eigenvalue on the imaginary axis";
    case RiccatiStatus::kSingularBasis:
      return "singular stable-subspace basis";
    case RiccatiStatus::kNotStabilising:
      return "not stabilising";
    case RiccatiStatus::kNotPsd:
      return "not positive semidefinite";
  }
  return "unknown";
}

double open_loop_hinf_norm_sq(double p, double v) {
  if (!std::isfinite(p) || !std::isfinite(v)) return std::numeric_limits<double>::quiet_NaN();
  if (!(p > 0.0) || !(v > 0.0)) return kInf;
  // s* = t - 1 with t^2 = (p + 1)^2 - v^2. For t >= 1 the peak value simplifies (no
  // cancellation) to F = (p + 1 + t) / (v^2 (p - 1 + t)); otherwise F = F(0) = 1 / p^2.
  const double t2 = (p + 1.0 - v) * (p + 1.0 + v);
  if (t2 > 1.0) {
    const double t = std::sqrt(t2);
    return (p + 1.0 + t) / (v * v * (p - 1.0 + t));
  }
  return 1.0 / (p * p);
}

double gamma_star(double p, double v) {
  if (!std::isfinite(p) || !std::isfinite(v)) return std::numeric_limits<double>::quiet_NaN();
  if (!(p > 0.0) || !(v > 0.0)) return 1.0;
  const double F = open_loop_hinf_norm_sq(p, v);
  return std::sqrt(F / (1.0 + F));
}

Mat2 error_model_a(double p, double v) {
  Mat2 A;
  A << 0.0, 1.0, -p, -v;
  return A;
}

double spectral_abscissa(const Mat2& M) {
  const double half_trace = 0.5 * M.trace();
  const double det = M.determinant();
  const double disc = half_trace * half_trace - det;
  if (!std::isfinite(disc)) return std::numeric_limits<double>::quiet_NaN();
  if (disc < 0.0) return half_trace;  // complex pair
  // Real pair without cancellation: l1 = h + sign(h) sqrt(disc), l2 = det / l1.
  const double root = std::sqrt(disc);
  const double l1 = half_trace >= 0.0 ? half_trace + root : half_trace - root;
  if (l1 == 0.0) return 0.0;
  return std::max(l1, det / l1);
}

HinfResult solve_hinf_riccati(const Mat2& A, const Vec2& B1, const Vec2& B2, const Mat2& CtC,
                              double gamma, const RiccatiOptions& options) {
  HinfResult r;
  r.gamma = gamma;
  if (!inputs_valid(A, B1, B2, CtC, gamma)) {
    r.status = RiccatiStatus::kBadInput;
    return r;
  }
  const Mat2 Q0 = symmetrised(CtC);
  const Mat2 G = quadratic_term(B1, B2, gamma);
  // Lanzon et al.: X_0 = 0; A_k = A + G X_k; Z_k stabilising for
  // A_k' Z + Z A_k - Z B2 B2' Z + F(X_k) = 0; X_{k+1} = X_k + Z_k. In exact arithmetic
  // F(X_{k+1}) = Z_k B1 B1' Z_k / gamma^2 >= 0; the constant term is recomputed as F(X_{k+1})
  // from X itself so that round-off does not accumulate (the step corrects its own residual).
  Mat2 X = Mat2::Zero();
  Mat2 Fx = Q0;
  double x1_norm = 0.0;
  double best_residual = kInf;
  Mat2 best_X = X;
  int stalled = 0;
  RiccatiStatus status = RiccatiStatus::kNotConverged;
  for (int k = 0; k < options.max_outer; ++k) {
    const Mat2 Ak = A + G * X;
    Mat2 Z = Mat2::Zero();
    if (!solve_lq_are(Ak, B2, Fx, options.max_inner, Z, r.inner_iterations)) {
      status = RiccatiStatus::kSubproblemFailed;
      break;
    }
    X = symmetrised(X + Z);
    r.iterations = k + 1;
    const double x_norm = X.norm();
    if (k == 0) x1_norm = std::max(x_norm, std::numeric_limits<double>::min());
    if (!X.allFinite() || x_norm > options.divergence_ratio * x1_norm) {
      status = RiccatiStatus::kDiverged;
      break;
    }
    Fx = symmetrised(riccati_lhs(A, G, Q0, X));
    const double res = relative_residual(A, G, Q0, X);
    if (res < options.tolerance) {
      status = RiccatiStatus::kConverged;
      best_X = X;
      best_residual = res;
      break;
    }
    if (res < best_residual) {
      stalled = 0;
      best_residual = res;
      best_X = X;
    } else {
      ++stalled;
    }
    // Round-off floor above `tolerance`: accept once the residual has stopped decreasing.
    if (stalled >= 3 && best_residual < options.accept_tolerance) {
      status = RiccatiStatus::kConverged;
      break;
    }
  }
  if (status == RiccatiStatus::kNotConverged && best_residual < options.accept_tolerance) {
    status = RiccatiStatus::kConverged;
  }
  finish(A, B2, G, Q0, status == RiccatiStatus::kConverged ? best_X : X, status, r);
  return r;
}

HinfResult solve_hinf_riccati(double p, double v, double gamma, const RiccatiOptions& options) {
  return solve_hinf_riccati(error_model_a(p, v), unit_b(), unit_b(), Mat2::Identity(), gamma,
                            options);
}

HinfResult solve_hinf_hamiltonian(const Mat2& A, const Vec2& B1, const Vec2& B2, const Mat2& CtC,
                                  double gamma) {
  HinfResult r;
  r.gamma = gamma;
  if (!inputs_valid(A, B1, B2, CtC, gamma)) {
    r.status = RiccatiStatus::kBadInput;
    return r;
  }
  const Mat2 Q0 = symmetrised(CtC);
  const Mat2 G = quadratic_term(B1, B2, gamma);
  Mat4 H;
  H << A, G, -Q0, -A.transpose();
  Eigen::ComplexSchur<Mat4> schur(H, true);
  if (schur.info() != Eigen::Success) {
    r.status = RiccatiStatus::kNotConverged;
    finish(A, B2, G, Q0, Mat2::Zero(), r.status, r);
    return r;
  }
  CMat4 T = schur.matrixT();
  CMat4 U = schur.matrixU();
  // Eigenvalues within this distance of the imaginary axis count as on it.
  const double axis_tol = 1e-9 * H.norm();
  int stable = 0;
  for (int i = 0; i < 4; ++i) {
    const double re = T(i, i).real();
    if (std::abs(re) <= axis_tol) {
      r.status = RiccatiStatus::kImaginaryAxis;
      finish(A, B2, G, Q0, Mat2::Zero(), r.status, r);
      return r;
    }
    if (re < 0.0) ++stable;
  }
  if (stable != 2) {
    r.status = RiccatiStatus::kImaginaryAxis;
    finish(A, B2, G, Q0, Mat2::Zero(), r.status, r);
    return r;
  }
  // Reorder the Schur form (bubble sort by unitary Givens swaps of adjacent diagonal entries)
  // so that the two stable eigenvalues lead; then U(:, 0:1) spans the stable subspace.
  for (int pass = 0; pass < 4; ++pass) {
    for (int k = 0; k < 3; ++k) {
      if (!(T(k, k).real() > 0.0 && T(k + 1, k + 1).real() < 0.0)) continue;
      // First column of the rotation: eigenvector (b, c - a) of [a b; 0 c] for eigenvalue c.
      const Complex a = T(k, k), b = T(k, k + 1), c = T(k + 1, k + 1);
      const Complex x1 = b, x2 = c - a;
      const double n = std::sqrt(std::norm(x1) + std::norm(x2));
      CMat4 Gr = CMat4::Identity();
      Gr(k, k) = x1 / n;
      Gr(k + 1, k) = x2 / n;
      Gr(k, k + 1) = -std::conj(x2 / n);
      Gr(k + 1, k + 1) = std::conj(x1 / n);
      T = (Gr.adjoint() * T * Gr).eval();
      T(k + 1, k) = Complex(0.0, 0.0);
      U = (U * Gr).eval();
    }
  }
  const CMat2 U1 = U.topLeftCorner<2, 2>();
  const CMat2 U2 = U.bottomLeftCorner<2, 2>();
  // U is unitary, so |det U1| is the product of the singular values of U1 (each <= 1).
  if (!(std::abs(U1.determinant()) > 1e-12)) {
    r.status = RiccatiStatus::kSingularBasis;
    finish(A, B2, G, Q0, Mat2::Zero(), r.status, r);
    return r;
  }
  const CMat2 Pc = U2 * U1.inverse();
  const Mat2 P = symmetrised(Pc.real());
  // The stable subspace of a real H is real: a sizeable imaginary part means a bad basis.
  if (!(Pc.imag().norm() <= 1e-6 * (P.norm() + 1e-300))) {
    r.status = RiccatiStatus::kSingularBasis;
    finish(A, B2, G, Q0, P, r.status, r);
    return r;
  }
  const bool ok = relative_residual(A, G, Q0, P) < 1e-8;
  finish(A, B2, G, Q0, P, ok ? RiccatiStatus::kConverged : RiccatiStatus::kNotConverged, r);
  return r;
}

HinfResult solve_hinf_hamiltonian(double p, double v, double gamma) {
  return solve_hinf_hamiltonian(error_model_a(p, v), unit_b(), unit_b(), Mat2::Identity(), gamma);
}

double hinf_norm_sweep(const Mat2& A_cl, const Vec2& B, const Eigen::Matrix<double, 3, 2>& C,
                       const Eigen::Vector3d& D, const SweepOptions& options, double* peak_omega) {
  if (!A_cl.allFinite() || !is_hurwitz(A_cl)) {
    if (peak_omega != nullptr) *peak_omega = std::numeric_limits<double>::quiet_NaN();
    return kInf;
  }
  // Eigenvalue moduli: a complex pair has |l|^2 = det; a real pair l1 l2 = det.
  const double half_trace = 0.5 * A_cl.trace();
  const double det = A_cl.determinant();
  const double disc = half_trace * half_trace - det;
  double lo_mod = std::sqrt(det), hi_mod = lo_mod;
  if (disc >= 0.0) {
    const double l1 = std::abs(half_trace) + std::sqrt(disc);
    hi_mod = l1;
    lo_mod = det / l1;
  }
  const double w_lo = options.omega_min > 0.0 ? options.omega_min : 1e-4 * lo_mod;
  const double w_hi = options.omega_max > 0.0 ? options.omega_max : 1e4 * hi_mod;
  const int n = std::max(options.points, 3);
  const double log_lo = std::log(w_lo), log_step = (std::log(w_hi) - log_lo) / (n - 1);
  auto omega_at = [&](int i) { return i == 0 ? 0.0 : std::exp(log_lo + (i - 1) * log_step); };
  auto f = [&](double w) { return gain_sq(A_cl, B, C, D, w); };

  double best = D.squaredNorm();  // omega -> infinity
  double best_w = kInf;
  auto consider = [&](double w, double value) {
    if (value > best) {
      best = value;
      best_w = w;
    }
  };
  // Golden-section maximisation of f on [a, b] (in log omega if `log_scale`).
  auto refine = [&](double a, double b, bool log_scale) {
    constexpr double kInvPhi = 0.6180339887498949;
    auto map = [&](double u) { return log_scale ? std::exp(u) : u; };
    double lo = log_scale ? std::log(a) : a, hi = log_scale ? std::log(b) : b;
    double u1 = hi - kInvPhi * (hi - lo), u2 = lo + kInvPhi * (hi - lo);
    double f1 = f(map(u1)), f2 = f(map(u2));
    for (int it = 0; it < 80; ++it) {
      if (f1 < f2) {
        lo = u1;
        u1 = u2;
        f1 = f2;
        u2 = lo + kInvPhi * (hi - lo);
        f2 = f(map(u2));
      } else {
        hi = u2;
        u2 = u1;
        f2 = f1;
        u1 = hi - kInvPhi * (hi - lo);
        f1 = f(map(u1));
      }
    }
    consider(map(u1), f1);
    consider(map(u2), f2);
  };

  // Grid index 0 is omega = 0, 1..n are log-spaced; scan with a rolling window of three.
  double f_prev = f(0.0);
  consider(0.0, f_prev);
  double f_cur = f(omega_at(1));
  consider(omega_at(1), f_cur);
  if (f_prev >= f_cur) refine(0.0, omega_at(1), false);
  for (int i = 1; i <= n; ++i) {
    const double f_next = i < n ? f(omega_at(i + 1)) : -1.0;
    if (i < n) consider(omega_at(i + 1), f_next);
    if (f_cur >= f_prev && f_cur >= f_next) {
      const double a = omega_at(i - 1);
      const double b = i < n ? omega_at(i + 1) : omega_at(i);
      refine(a, b, i - 1 != 0);  // linear next to omega = 0, else in log omega
    }
    f_prev = f_cur;
    f_cur = f_next;
  }
  if (peak_omega != nullptr) *peak_omega = best_w;
  return std::sqrt(best);
}

double closed_loop_hinf_norm(double p, double v, const Row2& K, const SweepOptions& options) {
  const Mat2 A_cl = error_model_a(p, v) + unit_b() * K;
  Eigen::Matrix<double, 3, 2> C;
  C.topRows<2>().setIdentity();
  C.row(2) = K;
  return hinf_norm_sweep(A_cl, unit_b(), C, Eigen::Vector3d::Zero(), options);
}

HinfResult kleinman_design(double p, double v, double gamma_factor) {
  return solve_hinf_riccati(p, v, gamma_factor * gamma_star(p, v));
}

namespace {

Mat2 weight_ctc(const HinfWeights& w) {
  Mat2 Q = Mat2::Zero();
  Q(0, 0) = w.c_e * w.c_e;
  Q(1, 1) = w.c_de * w.c_de;
  return Q;
}

bool weights_valid(const HinfWeights& w) {
  return std::isfinite(w.c_e) && std::isfinite(w.c_de) && std::isfinite(w.rho) && w.c_e >= 0.0 &&
         w.c_de >= 0.0 && w.rho > 0.0;
}

/// The general routes solve with B2 = b / rho, so their K = -B2' P = -b' P / rho: rescale to the
/// weighted gain K = -b' P / rho^2 and re-derive what depends on it.
void reweight(const Mat2& A, double rho, HinfResult& r) {
  r.K = -unit_b().transpose() * r.P / (rho * rho);
  r.closed_loop_abscissa = spectral_abscissa(A + unit_b() * r.K);
  if (r.feasible && min_eigenvalue_sym(r.P) > 0.0) {
    r.W = r.K * r.X;
  } else {
    r.X.setZero();
    r.W.setZero();
  }
}

}  // namespace

double weighted_open_loop_norm_sq(double p, double v, const HinfWeights& w, double* peak_s) {
  if (!std::isfinite(p) || !std::isfinite(v) || !weights_valid(w)) {
    if (peak_s != nullptr) *peak_s = std::numeric_limits<double>::quiet_NaN();
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (!(p > 0.0) || !(v > 0.0)) {
    if (peak_s != nullptr) *peak_s = 0.0;
    return kInf;
  }
  double s = 0.0;
  const double F = detail::weighted_peak_norm_sq(p, v, w.c_e * w.c_e, w.c_de * w.c_de, &s);
  if (peak_s != nullptr) *peak_s = s;
  return F;
}

double gamma_star(double p, double v, const HinfWeights& w) {
  if (!std::isfinite(p) || !std::isfinite(v) || !weights_valid(w)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (!(p > 0.0) || !(v > 0.0)) return w.rho;
  const double F = weighted_open_loop_norm_sq(p, v, w);
  const double r2 = w.rho * w.rho;
  return std::sqrt(r2 * F / (r2 + F));
}

namespace {

/// The weighted per-DOF form of a general route: B1 = b, B2 = b / rho, CtC = C1'C1, then K
/// rescaled. `route(A, B1, B2, CtC, gamma)` is one of the general solvers.
template <class Route>
HinfResult weighted_route(double p, double v, double gamma, const HinfWeights& w, Route route) {
  if (!weights_valid(w)) {
    HinfResult r;
    r.gamma = gamma;
    return r;
  }
  const Mat2 A = error_model_a(p, v);
  HinfResult r = route(A, unit_b(), Vec2(unit_b() / w.rho), weight_ctc(w), gamma);
  reweight(A, w.rho, r);
  return r;
}

}  // namespace

HinfResult solve_hinf_riccati(double p, double v, double gamma, const HinfWeights& w,
                              const RiccatiOptions& options) {
  return weighted_route(p, v, gamma, w,
                        [&](const Mat2& A, const Vec2& B1, const Vec2& B2, const Mat2& CtC,
                            double g) { return solve_hinf_riccati(A, B1, B2, CtC, g, options); });
}

HinfResult solve_hinf_hamiltonian(double p, double v, double gamma, const HinfWeights& w) {
  return weighted_route(p, v, gamma, w,
                        [](const Mat2& A, const Vec2& B1, const Vec2& B2, const Mat2& CtC,
                           double g) { return solve_hinf_hamiltonian(A, B1, B2, CtC, g); });
}

HinfResult riccati_closed_form(double p, double v, double gamma, const HinfWeights& w) {
  HinfResult r;
  r.gamma = gamma;
  if (!std::isfinite(p) || !std::isfinite(v) || !(p > 0.0) || !(v > 0.0) ||
      !std::isfinite(gamma) || !(gamma > 0.0) || !weights_valid(w)) {
    r.status = RiccatiStatus::kBadInput;
    return r;
  }
  const double kappa = 1.0 / (gamma * gamma) - 1.0 / (w.rho * w.rho);
  const double ce2 = w.c_e * w.c_e, cde2 = w.c_de * w.c_de;
  const Mat2 A = error_model_a(p, v);
  double a = 0, c = 0, d = 0, root1 = 0, root2 = 0;
  if (!detail::closed_form_p(p, v, kappa, ce2, cde2, &a, &c, &d, &root1, &root2)) {
    r.status = RiccatiStatus::kNotConverged;
    return r;
  }
  r.P << a, c, c, d;
  r.K = Row2(-c, -d) / (w.rho * w.rho);
  const Mat2 G = kappa * unit_b() * unit_b().transpose();
  r.relative_residual = relative_residual(A, G, weight_ctc(w), r.P);
  r.closed_loop_abscissa = spectral_abscissa(A + unit_b() * r.K);
  // A + kappa b b' P = [0 1; -root1 -root2]: Hurwitz by construction.
  Mat2 Aw;
  Aw << 0.0, 1.0, -root1, -root2;
  r.worst_case_abscissa = spectral_abscissa(Aw);
  const double det = a * d - c * c;
  if (!(a > 0.0) || !(det > 0.0) || !std::isfinite(det)) {
    r.status = RiccatiStatus::kNotPsd;
    return r;
  }
  r.status = RiccatiStatus::kConverged;
  r.feasible = true;
  r.X << d / det, -c / det, -c / det, a / det;
  r.W = r.K * r.X;
  return r;
}

double closed_loop_hinf_norm(double p, double v, const Row2& K, const HinfWeights& w,
                             const SweepOptions& options) {
  const Mat2 A_cl = error_model_a(p, v) + unit_b() * K;
  Eigen::Matrix<double, 3, 2> C = Eigen::Matrix<double, 3, 2>::Zero();
  C(0, 0) = w.c_e;
  C(1, 1) = w.c_de;
  C.row(2) = w.rho * K;
  return hinf_norm_sweep(A_cl, unit_b(), C, Eigen::Vector3d::Zero(), options);
}

HinfResult kleinman_design(double p, double v, double gamma_factor, const HinfWeights& w) {
  return riccati_closed_form(p, v, gamma_factor * gamma_star(p, v, w), w);
}

LmiSeed lmi_feasible_seed(const HinfResult& design, double shrink) {
  LmiSeed seed;
  if (!design.feasible || !(shrink > 0.0 && shrink < 1.0)) return seed;
  if (!(min_eigenvalue_sym(design.P) > 0.0)) return seed;
  seed.X = (1.0 - shrink) * symmetrised(design.P.inverse());
  seed.W = design.K * seed.X;
  seed.valid = seed.X.allFinite() && seed.W.allFinite();
  return seed;
}

}  // namespace uvms::control

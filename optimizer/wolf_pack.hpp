#pragma once
// Wolf Pack Algorithm (Wu & Zhang), the algorithm the paper calls "GWO": a leader, searching
// wolves that scout (eq. 32), encircling wolves that run to the leader (eq. 33/34) and besiege it
// (eq. 35), and a "strong survive" renewal of the worst wolves. Minimisation: better = lower cost.
//
// Readings pinned by the design (DESIGN.md section 7):
//  - N_s = round(alpha N) searching wolves, N_e = N - N_s - 1 encircling wolves, one leader.
//  - step_a[d] = s |hi[d] - lo[d]|, step_b = 2 step_a, step_c = step_a / 2 (per dimension; the
//    paper's printed "/S" would make the step 100 times the box).
//  - distance to the leader = mean absolute per-dimension difference (wolf_distance), compared with
//    d_near = sum_d |hi[d] - lo[d]| / (D omega) (eq. 34).
//  - searching trial x + sin(2 pi t / T_max) step_a uses the SAME scalar sin for every dimension,
//    as the paper prints it (so a searching wolf scouts along the box diagonal only); trials with
//    |sin| < 1e-12 (t = T_max/2 and t = T_max) are skipped, they are the wolf's own point.
//  - calling moves each dimension by step_b towards the leader, lands on it when closer than
//    step_b, does not move a dimension already on it; every step is evaluated and always taken.
//  - besieging trial x + lambda step_c |G - x| with lambda ~ U[-1, 1] drawn per dimension and per
//    step; greedy acceptance.
//  - after each iteration the round(beta N_e) worst wolves are regenerated around the leader.
//  - every trial is clipped to the box; the budget is checked before every evaluation.
//
// Choices where the paper is silent (each documented at its field / in wolf_pack.cpp):
//  - roles: at the start of every iteration the pack is ranked by cost (ties by index); the best
//    wolf leads, the next N_s are the searching wolves, the remaining N_e (the worst) encircle.
//  - a searching wolf's trials start from its current (already improved) position; a wolf that
//    becomes the leader stops scouting / running / besieging (the leader only calls). The old
//    leader keeps its position and simply idles for the rest of that iteration.
//  - calling checks the distance before each step (a wolf already within d_near does not run).
//  - a trial identical to the point it is derived from is not evaluated (its cost is known):
//    a besieging wolf that sits on the leader stops besieging, a besieging trial that clipping
//    leaves on the wolf's own point is skipped (the step still counts), a calling wolf landing
//    exactly on the leader takes the leader's cost.
//  - lambda and the renewal draws come from the same mt19937_64 stream as the initial pack.
//  - renewal: the renewed wolves are drawn one by one uniformly in leader +- rho |hi[d] - lo[d]|,
//    each around the leader of that moment (a renewed wolf that beats the leader leads at once,
//    as in the other phases). rho (one scalar for the solve, starting at renewal_rho0) follows the
//    1/5 success rule of the (1+1)-ES draw by draw: it grows by exp(renewal_step) when the draw
//    beats the leader and shrinks so that it is stationary at renewal_target_success. This makes
//    the renewal radius scale-adaptive; it is what carries the pack below the fixed 1 %-of-range
//    scouting step (the scouting of eq. 32 cannot refine below it).
//  - the initial population: options.starts first (as many as fit), the rest uniform in the box
//    from std::mt19937_64(seed) with u = (rng() >> 11) * 2^-53 (portable, bit-reproducible).
//  - SolveResult::iterations counts the iterations begun (the last one may be cut short by the
//    budget or the target).
//  - budget below N: only as many initial wolves are evaluated as the budget allows; a zero
//    budget returns the first start (or the box centre) with cost = +infinity and evals = 0.

#include <cstddef>
#include <vector>

#include "optimizer/problem.hpp"

namespace uvms::opt {

/// Table 4 of the paper as defaults.
struct WolfPackParams {
  std::size_t num_max = 100;  ///< global iterations
  std::size_t n = 200;        ///< wolves (>= 3: a leader, one searching, one encircling wolf)
  std::size_t t_max = 100;    ///< searching (scouting) repetitions per searching wolf
  std::size_t k_max = 10;     ///< running (calling) steps per encircling wolf
  std::size_t e_max = 20;     ///< attacking (besieging) steps per encircling wolf
  double alpha = 0.7;         ///< searching-wolf fraction, in (0, 1)
  double omega = 50;          ///< distance determinant factor (eq. 34), > 0
  double s = 0.01;            ///< step length factor, > 0
  double beta = 0.5;          ///< renewal fraction of the encircling wolves, in [0, 1]

  // Not in the paper (see the header comment): the adaptive renewal radius.
  double renewal_rho0 = 0.1;  ///< initial renewal radius as a fraction of each range, in (0, 1]
  double renewal_rho_min = 1e-15;  ///< floor of rho, > 0 (keeps the radius from vanishing)
  /// Success rate of renewal draws at which rho stays put (the 1/5 rule), in (0, 1).
  double renewal_target_success = 0.2;
  /// ln of rho's growth on a successful draw, > 0; a failure shrinks it by
  /// step * target / (1 - target), so rho is stationary at the target success rate.
  double renewal_step = 0.2;
};

/// The quantities derived from the parameters and the box (pure; pinned by a unit test).
struct WolfPackDerived {
  std::size_t n_searching = 0, n_encircling = 0, n_renewed = 0;
  std::vector<double> step_a, step_b, step_c;
  double d_near = 0;
};

WolfPackDerived derive(const WolfPackParams& params, const Bounds& bounds);

/// The distance between two wolves: the mean absolute per-dimension difference.
double wolf_distance(const double* a, const double* b, std::size_t dim);

class WolfPack : public Algorithm {
 public:
  /// Throws std::invalid_argument for out-of-range parameters.
  explicit WolfPack(const WolfPackParams& params = {});

  std::string name() const override { return "wolf_pack"; }
  SolveResult solve(const CostFunction& cost, const Bounds& bounds,
                    const SolveOptions& options) const override;

  const WolfPackParams& params() const { return params_; }

 private:
  WolfPackParams params_;
};

}  // namespace uvms::opt

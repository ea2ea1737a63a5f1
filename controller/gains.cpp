#include "controller/gains.hpp"

#include <algorithm>
#include <string>

#include "controller/riccati.hpp"

namespace uvms::control {

DofWeights dof_weights(const config::HinfSection& hinf) {
  DofWeights w{};
  for (int i = 0; i < 12; ++i) {
    const config::HinfGroupWeights g = config::resolved_weights(hinf, i < 6 ? 0 : 1);
    w[static_cast<std::size_t>(i)] = HinfWeights{.c_e = g.c_e, .c_de = g.c_de, .rho = g.rho};
  }
  return w;
}

GainSet default_gains(const config::GainsSection& c, const config::HinfSection& hinf) {
  const DofWeights weights = dof_weights(hinf);
  GainSet g;
  g.gamma = 0;
  for (int i = 0; i < 12; ++i) {
    const auto k = static_cast<std::size_t>(i);
    g.p(i) = c.p[k];
    g.v(i) = c.v[k];
    g.lambda(i) = c.lambda[k];
    const HinfResult design = kleinman_design(c.p[k], c.v[k], c.gamma_factor, weights[k]);
    const LmiSeed seed = lmi_feasible_seed(design);
    if (!design.feasible || !seed.valid) {
      throw std::invalid_argument("gains: the default H-infinity design of DOF " +
                                  std::to_string(i) + " (p = " + std::to_string(c.p[k]) +
                                  ", v = " + std::to_string(c.v[k]) + ") is infeasible: " +
                                  to_string(design.status));
    }
    g.x11(i) = seed.X(0, 0);
    g.x12(i) = seed.X(0, 1);
    g.x22(i) = seed.X(1, 1);
    g.w1(i) = seed.W(0);
    g.w2(i) = seed.W(1);
    g.gamma = std::max(g.gamma, design.gamma);
  }
  if (!derive_feedback(g)) {
    throw std::invalid_argument("gains: a default X block is not positive definite");
  }
  return g;
}

}  // namespace uvms::control

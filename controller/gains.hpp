#pragma once
// The scenario's default gains (before the optimiser's first solution) and the conventional
// H-infinity design of the `hinf_kleinman` law.

#include <array>
#include <stdexcept>

#include "config/control_section.hpp"
#include "controller/laws.hpp"
#include "controller/riccati.hpp"

namespace uvms::control {

/// Per-DOF performance-output weights (DOFs 0-5 the vehicle group, 6-11 the arm) of `hinf:`.
using DofWeights = std::array<HinfWeights, 12>;
DofWeights dof_weights(const config::HinfSection& hinf);

/// Default gain set: P, V and lambda from the `gains` section; per DOF the weighted H-infinity
/// design at gamma = gamma_factor * gamma*(p_i, v_i) (closed-form Riccati,
/// controller/riccati.hpp), sent as the LMI variables of its feasible seed
/// X = (1 - 1e-3) P^-1, W = K X, so K = W X^-1 is the Riccati gain; gamma = max over DOFs.
/// seq = 0. Throws std::invalid_argument if a design is infeasible (a gamma_factor <= 1 or
/// non-positive p, v).
GainSet default_gains(const config::GainsSection& gains, const config::HinfSection& hinf);

}  // namespace uvms::control

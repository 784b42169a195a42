#pragma once
/// The exact gradient of a rollout cost with respect to the via-point targets (reverse pass
/// over the attractor and IK steps, DESIGN.md "Exact gradients through the rollout").
#include "solver/optim/movement_problem.h"

namespace motif::opt {

/// The rollout adjoint as a MovementSetup::adjoint hook; empty while no exact reverse pass
/// is built into this library (requests must then ask for the finite-difference variant).
RolloutAdjoint RolloutAdjointFunction();

}  // namespace motif::opt

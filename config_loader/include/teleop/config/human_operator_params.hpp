#pragma once
// Forwarding header: HumanOperatorParams lives with the simulated person it parameterises
// (sim/include/teleop/sim/human_operator_params.hpp). Kept so that older includes compile.

#include <teleop/sim/human_operator_params.hpp>

namespace teleop::config {
using HumanOperatorParams = sim::HumanOperatorParams;
}  // namespace teleop::config

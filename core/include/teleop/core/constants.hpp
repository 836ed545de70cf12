#pragma once
// Mathematical constants shared by the core, the simulator, the tools and the tests.

namespace teleop::core {

/// pi, to double precision.
constexpr double kPi = 3.14159265358979323846;
/// 2 pi (one turn, rad).
constexpr double kTwoPi = 2.0 * kPi;

}  // namespace teleop::core

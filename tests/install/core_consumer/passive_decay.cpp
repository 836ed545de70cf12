// Steps the passive fixture's proxy (eq. 18-21) with the master held still, through the installed
// teleop::core, and compares the coupling error after 1 s with the exact exponential decay.
// Built against an install tree by ctest Install.CoreConsumer and Install.PkgConfigCore.
#include <teleop/core/fixtures.hpp>
#include <teleop/core/types.hpp>

#include <cmath>
#include <cstdio>

int main() {
  using teleop::core::Vec3;
  teleop::core::CouplingParams coupling;
  coupling.stiffness = 0.2;  // K_r, N/m
  coupling.damping = 0.35;   // b, N s/m
  teleop::core::PassiveParams passive;
  passive.preferred_gain = 2.0;  // k_delta
  passive.attenuation = 0.25;    // k_tau
  const double k_s = 1.5;        // m/(N s)
  // Forward (delta_d . f_r >= 0, eq. 20): rates g K_r / (1 + g b), g = k_S k_delta along delta_d
  // and g = k_S k_delta k_tau across it.
  const teleop::core::ProxyLaw law = teleop::core::PassiveLaw(coupling, passive, k_s, true);
  const Vec3 direction(1.0, 0.0, 0.0);
  const Vec3 master(0.01, 0.02, -0.01);  // m
  Vec3 proxy = Vec3::Zero();
  const double dt = 1e-3;
  for (int i = 0; i < 1000; ++i) {
    proxy = teleop::core::AdvanceProxy(law, direction, master, proxy, dt);
  }
  const double g_along = k_s * passive.preferred_gain;
  const double g_across = g_along * passive.attenuation;
  const double rate_along = g_along * coupling.stiffness / (1.0 + g_along * coupling.damping);
  const double rate_across = g_across * coupling.stiffness / (1.0 + g_across * coupling.damping);
  const Vec3 expected(0.01 * std::exp(-rate_along), 0.02 * std::exp(-rate_across),
                      -0.01 * std::exp(-rate_across));
  const Vec3 error = master - proxy;
  const double deviation = (error - expected).norm();
  std::printf("error after 1 s: %.9f %.9f %.9f m (exact %.9f %.9f %.9f), deviation %.3g m\n",
              error.x(), error.y(), error.z(), expected.x(), expected.y(), expected.z(), deviation);
  // The proxy law's solution is exact per step: only rounding separates the two.
  return deviation < 1e-12 && std::abs(error.x() - 0.01) > 1e-3 ? 0 : 1;
}

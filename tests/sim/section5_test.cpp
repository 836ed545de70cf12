#include <teleop/recording/trajectory.hpp>
#include <teleop/sim/section5.hpp>

#include <teleop/config/sim_params.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace teleop::sim {
namespace {

config::TeleopConfig TableOne() {
  return config::LoadConfigFile(std::string(TELEOP_TEST_SOURCE_DIR) + "/config/paper_table1.yaml");
}

/// The section V run of `config` (at its sim.rate_hz) in the lockstep simulator.
std::vector<SimSample> RunSection5(const config::TeleopConfig& config,
                                   core::FixtureSelection fixture, double duration,
                                   double release_at) {
  return RunSimulation(Section5Params(config::SimParamsFor(config), fixture, duration, release_at),
                       recording::BuildGuidanceField(config.trajectory));
}

double RelativeErrorToClosedForm(const config::TeleopConfig& config) {
  const auto samples = RunSection5(config, {core::FixtureKind::kActive, true}, 20.0, -1.0);
  const double rate = ActiveRate(config.engine);
  double worst = 0.0, peak = 0.0;
  for (const auto& s : samples) {
    const double exact =
        ActiveStepVelocity(config.master_plant.mass, config.engine.coupling.stiffness, rate,
                           config.op.step_force.x(), s.time);
    worst = std::max(worst, std::abs(s.master_velocity.x() - exact));
    peak = std::max(peak, std::abs(exact));
  }
  return worst / peak;
}

TEST(SectionV, ActiveStepResponseConvergesToTheClosedFormOfG) {
  // Section V ignores sampling; our loop holds the force over each period (a zero-order hold),
  // which differs from the continuous G(s) by O(dt) (docs/results.md). So: first-order convergence
  // as the rate grows, and 1e-3 relative to the peak once sampling is negligible.
  for (double k_pf : {0.0, 1.0}) {
    config::TeleopConfig config = TableOne();
    config.engine.active.velocity_gain = k_pf;
    // Table I as it stands (k_pf = 0) gives the paper's own a = k_r / (1 + b).
    EXPECT_NEAR(ActiveRate(config.engine), 0.2 / (1.35 + k_pf), 1e-15);
    double previous = 0.0;
    for (double rate : {1000.0, 4000.0, 16000.0}) {
      config.sim.rate_hz = rate;
      const double error = RelativeErrorToClosedForm(config);
      if (rate == 1000.0) {
        EXPECT_LT(error, 1e-2);
      } else {
        EXPECT_NEAR(error / previous, 0.25, 0.05) << "first order in dt, rate " << rate;
      }
      previous = error;
    }
    EXPECT_LT(previous, 1e-3) << "k_pf " << k_pf;
  }
}

TEST(SectionV, ClosedFormIsTheInverseLaplaceTransformOfG) {
  // Check ActiveStepVelocity itself against a direct numerical integration of the continuous
  // model with a fine RK4 (independent of the engine).
  const double m = 0.06, k = 0.2, a = 0.2 / 1.35, f = 0.4;
  double xp = 0, xm = 0, vm = 0;
  const double h = 1e-4;
  auto derivative = [&](double p, double x, double v, double& dp, double& dx, double& dv) {
    dp = a * (x - p);
    dx = v;
    dv = (k * (p - x) + f) / m;
  };
  for (int i = 1; i <= 100000; ++i) {
    double k1[3], k2[3], k3[3], k4[3];
    derivative(xp, xm, vm, k1[0], k1[1], k1[2]);
    derivative(xp + h / 2 * k1[0], xm + h / 2 * k1[1], vm + h / 2 * k1[2], k2[0], k2[1], k2[2]);
    derivative(xp + h / 2 * k2[0], xm + h / 2 * k2[1], vm + h / 2 * k2[2], k3[0], k3[1], k3[2]);
    derivative(xp + h * k3[0], xm + h * k3[1], vm + h * k3[2], k4[0], k4[1], k4[2]);
    xp += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]);
    xm += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]);
    vm += h / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2]);
    if (i % 10000 == 0) {
      EXPECT_NEAR(vm, ActiveStepVelocity(m, k, a, f, i * h), 1e-9) << "t = " << i * h;
    }
  }
  // Final value theorem: v -> f a / k.
  EXPECT_NEAR(ActiveStepVelocity(m, k, a, f, 1e4), f * a / k, 1e-9);
}

TEST(SectionV, PassiveStepResponseOvershootsThenSettles) {
  const auto samples = RunSection5(TableOne(), {core::FixtureKind::kPassive, false}, 120.0, -1.0);
  double peak = 0.0;
  for (const auto& s : samples) peak = std::max(peak, s.master_velocity.x());
  // Steady state: f_h k_sv / (1 + k_sv b) along delta_d with k_delta = 1.
  const double expected = 0.4 / 1.35;
  const double final_velocity = samples.back().master_velocity.x();
  EXPECT_NEAR(final_velocity, expected, 0.01 * expected);
  EXPECT_GT(peak, 1.5 * expected) << "underdamped: overshoot";
  for (std::size_t i = samples.size() - 10000; i < samples.size(); ++i) {
    EXPECT_NEAR(samples[i].master_velocity.x(), expected, 0.05 * expected);
  }
}

// Envelope of |v_m - mean| over samples [first, last).
double Swing(const std::vector<SimSample>& samples, std::size_t first, std::size_t last) {
  double mean = 0.0;
  for (std::size_t i = first; i < last; ++i) mean += samples[i].master_velocity.x();
  mean /= static_cast<double>(last - first);
  double swing = 0.0;
  for (std::size_t i = first; i < last; ++i)
    swing = std::max(swing, std::abs(samples[i].master_velocity.x() - mean));
  return swing;
}

TEST(SectionV, PassiveWithSpeedGuidanceIsStableAndHoldsTheGuidedSpeed) {
  // v_d = 0 (table I): eq. 22 lowers k_S as the proxy speeds up. Steady proxy speed v* solves
  // v = k_S(v) f_h / (1 + b k_S(v)) with k_S(v) = k_sv exp(-k_p v); the master swings about it
  // on the coupling spring with a slowly decaying envelope (figure 3 "appears underdamped").
  const auto samples = RunSection5(TableOne(), {core::FixtureKind::kPassive, true}, 400.0, -1.0);
  double low = 0.0, high = 1.0;
  for (int i = 0; i < 100; ++i) {
    const double v = 0.5 * (low + high);
    const double k_s = std::exp(-5.0 * v);
    (k_s * 0.4 / (1.0 + 0.35 * k_s) > v ? low : high) = v;
  }
  double mean_proxy = 0.0;
  const std::size_t n = samples.size();
  for (std::size_t i = n - 100000; i < n; ++i) mean_proxy += samples[i].proxy_velocity.x();
  mean_proxy /= 100000.0;
  EXPECT_NEAR(mean_proxy, low, 0.02 * low);
  const double early = Swing(samples, 5000, 55000), late = Swing(samples, n - 50000, n);
  EXPECT_LT(late, early / 3.0) << "the swing decays: stable";
  for (const auto& s : samples) ASSERT_LT(std::abs(s.master_velocity.x()), 5.0);
}

TEST(SectionV, PassiveStopsWhenReleasedActiveKeepsDragging) {
  config::TeleopConfig base = TableOne();
  base.trajectory.speed.speed = 0.2;  // v_d > 0
  base.engine.active.velocity_gain = 1.0;
  const auto p = RunSection5(base, {core::FixtureKind::kPassive, true}, 200.0, 10.0);
  EXPECT_GT(std::abs(p[10000].master_velocity.x()), 0.05);  // moving when let go
  EXPECT_LT(std::abs(p.back().master_velocity.x()), 1e-3);
  EXPECT_LT(std::abs(p.back().proxy_velocity.x()), 1e-3);

  const auto a = RunSection5(base, {core::FixtureKind::kActive, true}, 200.0, 10.0);
  EXPECT_GT(a.back().master_velocity.x(), 0.01);
  EXPECT_LT(a.back().master_velocity.x(), 0.2);
}

}  // namespace
}  // namespace teleop::sim

// The population of operators: draws within the documented ranges, results independent of the
// thread count, and the analysis of claims on outcomes with known answers.
#include <teleop/config/sim_params.hpp>
#include <teleop/sim/population.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

namespace teleop::sim {
namespace {

TEST(OperatorDistributions, EveryDrawIsWithinItsRangeAndValid) {
  const HumanOperatorParams base;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const HumanOperatorParams p = DrawOperator(base, seed);
    for (const auto& d : OperatorDistributions()) {
      EXPECT_GE(p.*d.field, d.low) << d.key;
      EXPECT_LE(p.*d.field, d.high) << d.key;
    }
    EXPECT_LE(p.relaxed_stiffness, p.hand_stiffness);
    EXPECT_NO_THROW(p.Validate());
  }
  EXPECT_EQ(DrawOperator(base, 5).hand_damping, DrawOperator(base, 5).hand_damping);
  EXPECT_NE(DrawOperator(base, 5).hand_damping, DrawOperator(base, 6).hand_damping);
}

TEST(OperatorDistributions, LogUniformMedianIsTheGeometricMean) {
  // hand_stiffness: log-uniform on [100, 400] N/m, median sqrt(100 * 400) = 200 N/m.
  std::vector<double> k;
  for (std::uint64_t seed = 1; seed <= 2001; ++seed) {
    k.push_back(DrawOperator({}, seed).hand_stiffness);
  }
  std::nth_element(k.begin(), k.begin() + 1000, k.end());
  // The sample median of 2001 log-uniform draws: its log has sd ~ ln(4) / (2 sqrt(2001)) ~ 1.6 %.
  EXPECT_NEAR(std::log(k[1000] / 200.0), 0.0, 0.05);
}

PopulationSetup SmallPopulation(int threads) {
  PopulationSetup setup;
  setup.base.device = config::ExperimentDeviceFor(config::LoadConfigFile(
      std::string(std::getenv("TELEOP_SOURCE_DIR")) + "/config/experiment_omni.yaml"));
  setup.base.trials = 4;
  setup.operators = 3;
  setup.population_seed = 9;
  setup.threads = threads;
  setup.discovery_duration = 8.0;
  return setup;
}

TEST(Population, ResultsDoNotDependOnTheThreadCount) {
  const PopulationResult one = RunPopulation(SmallPopulation(1));
  const PopulationResult two = RunPopulation(SmallPopulation(2));
  ASSERT_EQ(one.operators.size(), 3u);
  ASSERT_EQ(two.operators.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(one.operators[i].table2, two.operators[i].table2) << i;
    EXPECT_EQ(one.operators[i].err_p, two.operators[i].err_p) << i;
    EXPECT_EQ(one.operators[i].err_s, two.operators[i].err_s) << i;
    ASSERT_EQ(one.operators[i].discovery.size(), 4u);
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(one.operators[i].discovery[k].late_error, two.operators[i].discovery[k].late_error);
      EXPECT_EQ(one.operators[i].discovery_control[k].late_error,
                two.operators[i].discovery_control[k].late_error);
    }
  }
  // Different operators differ, and the control really has no learning.
  EXPECT_NE(one.operators[0].params.hand_damping, one.operators[1].params.hand_damping);
  EXPECT_NE(one.operators[0].table2, one.operators[1].table2);
  EXPECT_GT(one.operators[0].params.learning_rate, 0.0);
  for (const auto& c : one.claims) {
    EXPECT_EQ(c.holds.size(), 3u) << c.id;
    EXPECT_LE(c.wilson.low, static_cast<double>(c.count) / 3.0) << c.id;
    EXPECT_GE(c.wilson.high, static_cast<double>(c.count) / 3.0) << c.id;
  }
}

// Hand-made outcomes with known answers: the claims count what they say.
OperatorOutcome Made(double freehand_t2, double passive_sg_slope, double fixture_err_p) {
  OperatorOutcome o;
  const int trials = 10;
  auto series = [&](double mean, double slope) {
    std::vector<double> v;
    for (int k = 0; k < trials; ++k) v.push_back(mean + slope * (k - 4.5) + 1e-6 * ((k * 7) % 3));
    return v;
  };
  o.table2 = {series(freehand_t2, 0.0), series(6e-4, passive_sg_slope), series(9e-4, 0.0),
              series(6e-4, -2e-5), series(9e-4, 0.0)};
  o.err_p = {series(0.02, 0.0), series(fixture_err_p, 0.0), series(fixture_err_p, 0.0),
             series(fixture_err_p, 0.0), series(fixture_err_p, 0.0)};
  o.err_s = {series(0.15, 0.0), series(0.10, 0.0), series(0.20, 0.0), series(0.10, 0.0),
             series(0.20, 0.0)};
  for (int k = 0; k < 4; ++k) {
    SpeedDiscoveryTrial t;
    t.profile = k;
    t.settled_error = 0.02;
    t.late_error = 0.01;
    o.discovery.push_back(t);
    t.late_error = 0.019;
    o.discovery_control.push_back(t);
  }
  return o;
}

const Claim& Find(const PopulationResult& r, const std::string& id) {
  for (const auto& c : r.claims) {
    if (c.id == id) return c;
  }
  throw std::runtime_error("no claim " + id);
}

TEST(Population, ClaimsCountWhatTheySay) {
  PopulationSetup setup;
  // Operator 0 holds everything; 1: freehand better than the fixtures with speed guidance (table
  // II order fails) and a flat passive_sg series (trend fails); 2: fixtures worse in Err_p.
  std::vector<OperatorOutcome> outcomes = {Made(1.3e-3, -2e-5, 0.004), Made(5e-4, 0.0, 0.004),
                                           Made(1.3e-3, -2e-5, 0.03)};
  const PopulationResult r = AnalysePopulation(setup, outcomes);
  EXPECT_EQ(Find(r, "table2_order").holds, (std::vector<bool>{true, false, true}));
  EXPECT_EQ(Find(r, "table2_trend_sg").holds, (std::vector<bool>{true, false, true}));
  EXPECT_EQ(Find(r, "table2_no_trend_without").count, 3);
  EXPECT_EQ(Find(r, "fig5").count, 3);
  EXPECT_EQ(Find(r, "table3_err_p").holds, (std::vector<bool>{true, true, false}));
  // Err_p 4 mm against 20 mm: an 80 % cut, above half of every one of the paper's cuts.
  EXPECT_EQ(Find(r, "table3_err_p_half_effect").holds, (std::vector<bool>{true, true, false}));
  EXPECT_EQ(Find(r, "table3_err_s").count, 3);
  const stats::Interval w = stats::WilsonInterval(2, 3);
  EXPECT_EQ(Find(r, "table2_order").wilson.low, w.low);
}

}  // namespace
}  // namespace teleop::sim

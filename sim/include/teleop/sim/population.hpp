#pragma once
// Section VI over a population of simulated operators (issue 16, docs/results-experiments.md):
// N operators drawn from the documented ranges of every human_operator parameter
// (OperatorDistributions(), sources in docs/operator.md), each running the whole protocol (table
// II, figure 5 with a no-learning control, table III) with its own seed, in parallel over
// operators; per claim of the paper, the fraction of operators for which it holds with its
// interval, and the statistics a paper would report (mean +- sd over operators, paired tests
// with effect sizes, the trend as a slope per condition).
// Results do not depend on the number of threads: operator i's parameters and seeds come from
// (population_seed, i) alone and every operator runs on its own objects.

#include <teleop/sim/experiments.hpp>
#include <teleop/sim/statistics.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace teleop::sim {

/// How one human_operator parameter varies between people.
struct ParameterDistribution {
  enum class Shape { kUniform, kLogUniform };
  const char* key;                     ///< human_operator key.
  double HumanOperatorParams::*field;  ///< The field drawn.
  Shape shape;
  double low, high;    ///< Range, in the field's unit.
  const char* source;  ///< Where the range comes from (docs/operator.md).
};
/// Every drawn parameter (all of HumanOperatorParams but memory_bins, a numerical resolution).
const std::vector<ParameterDistribution>& OperatorDistributions();
/// One operator: `base` with every parameter of OperatorDistributions() drawn from
/// std::mt19937_64(seed) in the table's order; relaxed_stiffness is capped at hand_stiffness.
HumanOperatorParams DrawOperator(const HumanOperatorParams& base, std::uint64_t seed);

struct PopulationSetup {
  ExperimentSetup base;  ///< Device, trials per condition; base.seed is unused.
  int operators = 100;
  std::uint64_t population_seed = 1;
  int threads = 2;                   ///< Worker threads (>= 1); results do not depend on it.
  double discovery_duration = 20.0;  ///< Speed-discovery trial length, s.
  double discovery_transient = 2.0;  ///< Left out of figure 5's early window, s.
  double alpha = 0.05;               ///< Significance level of the per-operator slope tests.
  /// Called from the worker threads after each operator (progress; may be empty).
  std::function<void()> on_operator_done;
};

/// Everything one operator produced.
struct OperatorOutcome {
  int index = 0;
  HumanOperatorParams params;
  std::vector<std::vector<double>> table2;  ///< [condition][trial], eq. 23, m^2/s.
  std::vector<SpeedDiscoveryTrial> discovery, discovery_control;  ///< Control: learning_rate 0.
  std::vector<std::vector<double>> err_p, err_s;  ///< [condition][trial], eq. 24-25 (completed), m.
  int unfinished = 0;  ///< Trajectory-matching trials that ended before the path did.
  /// Of those, the trials that ended more than 1 % of the path short of its end (final_s < 0.99).
  int unfinished_far = 0;
  /// [condition][trial]: the student's path memory error at the trial's start, m.
  std::vector<std::vector<double>> memory_error;
};

/// One claim of the paper, judged per operator.
struct Claim {
  std::string id;           ///< e.g. "table2_order".
  std::string description;  ///< What must hold for an operator.
  std::vector<bool> holds;  ///< Per operator.
  int count = 0;            ///< Operators for which it holds.
  stats::Interval wilson;   ///< 95 % Wilson interval of count / N.
};

/// A paired comparison of two conditions over the operators (operator means).
struct Comparison {
  std::string measure;  ///< "table2", "err_p", "err_s", "fig5".
  std::string a, b;     ///< Conditions: H1 a < b.
  stats::Summary a_summary, b_summary;
  double relative_effect = 0.0;        ///< mean over operators of 1 - a / b.
  double paper_relative_effect = 0.0;  ///< 1 - a / b from the paper's tables (NaN: none).
  stats::WilcoxonResult wilcoxon;      ///< a against b.
  double cohens_dz = 0.0;              ///< of a - b (negative: a smaller).
};

/// The trend over trials of one table II condition.
struct TrendSummary {
  std::string condition;
  stats::Summary slope;          ///< Per-operator OLS slope over trials 1..n, m^2/s per trial.
  int significant_decrease = 0;  ///< Operators with slope < 0 at p < alpha.
  int significant_increase = 0;
  stats::WilcoxonResult slopes_vs_zero;
};

/// A Spearman correlation between a drawn parameter and a claim's margin.
struct Sensitivity {
  std::string margin;  ///< Which margin (PopulationResult::margins).
  std::string parameter;
  double rho = 0.0;
};

struct PopulationResult {
  PopulationSetup setup;
  std::vector<OperatorOutcome> operators;
  std::vector<Claim> claims;
  std::vector<Comparison> comparisons;
  std::vector<TrendSummary> trends;
  /// Per margin name, per operator: how far a claim holds (> 0) or fails (< 0), relative.
  std::vector<std::pair<std::string, std::vector<double>>> margins;
  std::vector<Sensitivity> sensitivities;  ///< Every margin against every parameter.
  double seconds = 0.0;                    ///< Wall time of the runs.
};

/// Runs operator `index` of the population through the whole protocol (deterministic).
OperatorOutcome RunOperator(const PopulationSetup& setup, int index);
/// Runs the population and analyses it. Throws std::invalid_argument on a bad setup.
PopulationResult RunPopulation(const PopulationSetup& setup);
/// The analysis alone (claims, comparisons, trends, sensitivity) of outcomes already run.
PopulationResult AnalysePopulation(const PopulationSetup& setup,
                                   std::vector<OperatorOutcome> operators);
/// report.md (readable), operators.csv (one row per operator: its parameters and results),
/// claims.csv and comparisons.csv in `dir`.
void WritePopulation(const PopulationResult& result, const std::string& dir);

}  // namespace teleop::sim

// The operator population of section VI (sim/population.hpp): operators drawn from cited ranges,
// the experiments run for each on a thread pool, and the statistics a paper reports. Over 500
// lines on purpose: the draw, the runs and the summary tables are one pipeline whose steps share
// the outcome structs and would not read better apart.
#include <teleop/sim/population.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>

namespace teleop::sim {
namespace {

using Shape = ParameterDistribution::Shape;
using P = HumanOperatorParams;

// splitmix64 of (seed, a, b): independent streams per operator and purpose.
std::uint64_t Mix(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (a + 1) + 0xbf58476d1ce4e5b9ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Table II / III conditions, in TableConditions() order.
constexpr int kFreehand = 0, kPassiveSg = 1, kPassive = 2, kActiveSg = 3, kActive = 4;
constexpr int kConditions = 5;
const char* const kNames[kConditions] = {"freehand", "passive_sg", "passive", "active_sg",
                                         "active"};
// The paper's tables (units as printed; only ratios are compared).
constexpr double kPaperTable2[kConditions] = {13.23, 7.17, 11.06, 6.25, 7.36};
constexpr double kPaperErrP[kConditions] = {73.6, 10.1, 10.1, 29.21, 9.8};
constexpr double kPaperErrS[kConditions] = {152.9, 83.1, 185.3, 100.6, 161.5};

double Mean(const std::vector<double>& v) { return stats::Describe(v).mean; }

// Figure 5 per operator and profile kind: mean over its trials of that kind.
struct Fig5 {
  double settled = 0.0, late = 0.0;
  int trials = 0;
};
Fig5 Figure5(const std::vector<SpeedDiscoveryTrial>& trials, bool sinusoidal) {
  const auto profiles = SpeedDiscoveryProfiles();
  Fig5 f;
  for (const auto& t : trials) {
    if (profiles[static_cast<std::size_t>(t.profile)].sinusoidal != sinusoidal) continue;
    f.settled += t.settled_error;
    f.late += t.late_error;
    ++f.trials;
  }
  if (f.trials > 0) {
    f.settled /= f.trials;
    f.late /= f.trials;
  }
  return f;
}

stats::SlopeResult Trend(const std::vector<double>& errors) {
  std::vector<double> trial(errors.size());
  for (std::size_t k = 0; k < errors.size(); ++k) trial[k] = static_cast<double>(k + 1);
  return stats::OlsSlope(trial, errors);
}

std::string Fixed(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}
std::string MeanSd(const stats::Summary& s, double scale, int digits) {
  return Fixed(s.mean * scale, digits) + " +- " + Fixed(s.sd * scale, digits);
}
std::string PValue(double p) {
  if (p < 1e-4) return "<1e-4";
  char text[32];
  std::snprintf(text, sizeof text, "%.2g", p);
  return text;
}

// Median [first quartile - third quartile] (nearest rank), robust to a diverged operator.
std::string MedianIqr(std::vector<double> v, int digits) {
  if (v.empty()) return "-";
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  const double median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return Fixed(median, digits) + " [" + Fixed(v[n / 4], digits) + "-" +
         Fixed(v[(3 * n) / 4], digits) + "]";
}

std::ofstream OpenOut(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
  return out;
}

}  // namespace

const std::vector<ParameterDistribution>& OperatorDistributions() {
  static const std::vector<ParameterDistribution> table = {
      {"visual_delay", &P::visual_delay, Shape::kUniform, 0.15, 0.25,
       "visuomotor reaction 150-250 ms (Miall et al. 1993)"},
      {"haptic_delay", &P::haptic_delay, Shape::kUniform, 0.05, 0.10,
       "long-latency proprioceptive responses 50-100 ms (Pruszynski & Scott 2012)"},
      {"bandwidth", &P::bandwidth, Shape::kUniform, 1.0, 2.0,
       "voluntary movement bandwidth ~1-2 Hz (Brooks 1990)"},
      {"hand_mass", &P::hand_mass, Shape::kLogUniform, 0.05, 0.2,
       "fingers and part of the hand on a pen grip (Hajian & Howe 1997)"},
      {"hand_stiffness", &P::hand_stiffness, Shape::kLogUniform, 100.0, 400.0,
       "fingertip / pen-grip stiffness 100-400 N/m (Hajian & Howe 1997)"},
      {"hand_damping", &P::hand_damping, Shape::kLogUniform, 1.0, 5.0,
       "1-5 N s/m (Hajian & Howe 1997)"},
      {"relaxed_stiffness", &P::relaxed_stiffness, Shape::kLogUniform, 10.0, 100.0,
       "a loose grip: fingertip stiffness falls with grip force (Hajian & Howe 1997); "
       "1/10-1/2 of K_h's default"},
      {"tremor_frequency", &P::tremor_frequency, Shape::kUniform, 8.0, 12.0,
       "physiological tremor 8-12 Hz (Elble & Koller 1990)"},
      {"tremor_bandwidth", &P::tremor_bandwidth, Shape::kUniform, 1.0, 3.0,
       "spectral peak width of physiological tremor (Elble & Koller 1990)"},
      {"tremor_amplitude", &P::tremor_amplitude, Shape::kLogUniform, 10e-6, 60e-6,
       "tens of um RMS at a hand-held tool tip (Riviere, Rader & Thakor 1998)"},
      {"force_noise_floor", &P::force_noise_floor, Shape::kLogUniform, 0.005, 0.02,
       "force steadiness at low forces (Jones, Hamilton & Wolpert 2002)"},
      {"force_noise_fraction", &P::force_noise_fraction, Shape::kUniform, 0.01, 0.05,
       "signal-dependent noise, CV 1-5 % (Jones, Hamilton & Wolpert 2002)"},
      {"force_noise_cutoff", &P::force_noise_cutoff, Shape::kUniform, 3.0, 8.0,
       "motor-unit force fluctuations below ~10 Hz (Jones et al. 2002)"},
      {"speed_error", &P::speed_error, Shape::kLogUniform, 0.05, 0.15,
       "speed Weber fraction 5-10 % (McKee 1981) plus production noise"},
      {"speed_error_time", &P::speed_error_time, Shape::kLogUniform, 0.5, 2.0,
       "drift over one to a few seconds (van Beers 2009)"},
      {"guidance_yield", &P::guidance_yield, Shape::kLogUniform, 0.5, 2.0,
       "operators relax, give way or resist a guidance (Abbink, Mulder & Boer 2012): "
       "a factor 2 either side of 'do not resist'"},
      {"path_correction_time", &P::path_correction_time, Shape::kUniform, 0.2, 0.5,
       "one to two visuomotor reaction times"},
      {"learning_rate", &P::learning_rate, Shape::kUniform, 0.1, 0.3,
       "trial-to-trial adaptation 0.1-0.3 (Thoroughman & Shadmehr 2000; Smith et al. 2006)"},
      {"memory_weight", &P::memory_weight, Shape::kUniform, 0.3, 0.7,
       "memory against display, equal +- 0.2 (no source; principle)"},
      {"comfortable_speed", &P::comfortable_speed, Shape::kLogUniform, 0.05, 0.2,
       "self-paced tracing and drawing speeds 0.05-0.2 m/s"},
      {"path_memory_error", &P::path_memory_error, Shape::kLogUniform, 0.01, 0.04,
       "reproducing remembered positions without vision: cm (Soechting & Flanders 1989)"},
      {"speed_memory_error", &P::speed_memory_error, Shape::kUniform, 0.1, 0.3,
       "reproduced movement tempo errors 10-30 %"},
      // Drawn after the others, so that every operator keeps the values drawn before these existed.
      {"path_memory_shift", &P::path_memory_shift, Shape::kLogUniform, 0.005, 0.04,
       "remembered targets reached without vision miss by cm (Soechting & Flanders 1989)"},
      {"path_memory_scale", &P::path_memory_scale, Shape::kUniform, 0.05, 0.2,
       "haptically explored lengths and sizes misjudged by 10-20 % (Lederman, Klatzky & "
       "Barber 1985)"},
      {"haptic_position_sd", &P::haptic_position_sd, Shape::kLogUniform, 0.005, 0.02,
       "proprioceptive hand localisation sd ~1 cm, 0.5-2 cm with direction (van Beers, Sittig "
       "& Denier van der Gon 1998)"},
  };
  return table;
}

HumanOperatorParams DrawOperator(const HumanOperatorParams& base, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  HumanOperatorParams p = base;
  for (const auto& d : OperatorDistributions()) {
    const double u = unit(random);
    p.*d.field = d.shape == Shape::kUniform
                     ? d.low + u * (d.high - d.low)
                     : std::exp(std::log(d.low) + u * (std::log(d.high) - std::log(d.low)));
  }
  p.relaxed_stiffness = std::min(p.relaxed_stiffness, p.hand_stiffness);
  p.Validate();
  return p;
}

OperatorOutcome RunOperator(const PopulationSetup& setup, int index) {
  const auto i = static_cast<std::uint64_t>(index);
  OperatorOutcome o;
  o.index = index;
  o.params = DrawOperator(setup.base.device.human_operator, Mix(setup.population_seed, i, 1));
  ExperimentSetup e = setup.base;
  e.device.human_operator = o.params;
  e.seed = Mix(setup.population_seed, i, 2);
  e.keep_traces = false;
  for (const auto& c : RunSpeedMatching(e)) o.table2.push_back(c.errors);
  o.discovery = RunSpeedDiscovery(e, setup.discovery_duration, setup.discovery_transient);
  ExperimentSetup control = e;  // The same operator and seed, without learning.
  control.device.human_operator.learning_rate = 0.0;
  o.discovery_control =
      RunSpeedDiscovery(control, setup.discovery_duration, setup.discovery_transient);
  const TrajectoryResult t = RunTrajectoryMatching(e, TrajectoryTask{}, "");
  for (const auto& c : t.conditions) {
    o.err_p.push_back(c.errors);
    o.err_s.push_back(c.speed_errors);
    for (bool f : c.finished) o.unfinished += f ? 0 : 1;
    for (double s : c.final_s) o.unfinished_far += s < 0.99 ? 1 : 0;
    o.memory_error.push_back(c.memory_errors);
  }
  return o;
}

PopulationResult RunPopulation(const PopulationSetup& setup) {
  if (setup.operators < 2 || setup.threads < 1 || setup.base.trials < 4) {
    throw std::invalid_argument(
        "population: expected >= 2 operators, >= 1 thread and >= 4 trials, found " +
        std::to_string(setup.operators) + ", " + std::to_string(setup.threads) + " and " +
        std::to_string(setup.base.trials));
  }
  const auto start = std::chrono::steady_clock::now();
  std::vector<OperatorOutcome> outcomes(static_cast<std::size_t>(setup.operators));
  std::atomic<int> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    for (int i = next++; i < setup.operators; i = next++) {
      try {
        outcomes[static_cast<std::size_t>(i)] = RunOperator(setup, i);
        if (setup.on_operator_done) setup.on_operator_done();
      } catch (...) {
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
    }
  };
  std::vector<std::thread> workers;
  for (int k = 1; k < std::min(setup.threads, setup.operators); ++k) workers.emplace_back(work);
  work();
  for (auto& w : workers) w.join();
  if (failure) std::rethrow_exception(failure);
  PopulationResult r = AnalysePopulation(setup, std::move(outcomes));
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

PopulationResult AnalysePopulation(const PopulationSetup& setup,
                                   std::vector<OperatorOutcome> operators) {
  PopulationResult r;
  r.setup = setup;
  r.operators = std::move(operators);
  const std::size_t n = r.operators.size();
  // Operator-level numbers.
  std::vector<std::vector<double>> t2(kConditions), ep(kConditions), es(kConditions),
      slope(kConditions), slope_p(kConditions), relative_slope(kConditions);
  std::vector<double> fig[2][4];  // [kind][settled, late, control settled, control late]
  for (const auto& o : r.operators) {
    for (int c = 0; c < kConditions; ++c) {
      t2[c].push_back(Mean(o.table2[c]));
      ep[c].push_back(Mean(o.err_p[c]));
      es[c].push_back(Mean(o.err_s[c]));
      const stats::SlopeResult s = Trend(o.table2[c]);
      slope[c].push_back(s.slope);
      slope_p[c].push_back(s.p_two_sided);
      relative_slope[c].push_back(s.slope / Mean(o.table2[c]));
    }
    for (int kind = 0; kind < 2; ++kind) {
      const Fig5 l = Figure5(o.discovery, kind == 1), c = Figure5(o.discovery_control, kind == 1);
      fig[kind][0].push_back(l.settled);
      fig[kind][1].push_back(l.late);
      fig[kind][2].push_back(c.settled);
      fig[kind][3].push_back(c.late);
    }
  }
  const double alpha = setup.alpha;
  auto claim = [&](std::string id, std::string description, auto&& holds) {
    Claim c{std::move(id), std::move(description), {}, 0, {}};
    for (std::size_t i = 0; i < n; ++i) {
      c.holds.push_back(holds(i));
      c.count += c.holds.back() ? 1 : 0;
    }
    c.wilson = stats::WilsonInterval(c.count, static_cast<int>(n));
    r.claims.push_back(std::move(c));
  };
  auto decreasing = [&](int c, std::size_t i) { return slope[c][i] < 0 && slope_p[c][i] < alpha; };
  auto flat = [&](int c, std::size_t i) { return slope_p[c][i] >= alpha; };
  claim("table2_order",
        "table II: passive and active with speed guidance below freehand and below themselves "
        "without it (4 comparisons of the operator's 10-trial means)",
        [&](std::size_t i) {
          return t2[kPassiveSg][i] < t2[kFreehand][i] && t2[kPassiveSg][i] < t2[kPassive][i] &&
                 t2[kActiveSg][i] < t2[kFreehand][i] && t2[kActiveSg][i] < t2[kActive][i];
        });
  claim("table2_trend_sg",
        "table II trend: the error decreases over the series with speed guidance (OLS slope < 0, "
        "p < 0.05, for both fixtures)",
        [&](std::size_t i) { return decreasing(kPassiveSg, i) && decreasing(kActiveSg, i); });
  claim("table2_trend_sg_direction",
        "table II trend, weaker: both slopes with speed guidance negative (point estimate)",
        [&](std::size_t i) { return slope[kPassiveSg][i] < 0 && slope[kActiveSg][i] < 0; });
  claim("table2_no_trend_without",
        "table II: no trend without speed guidance (freehand, passive, active: slope not "
        "different from 0 at p < 0.05)",
        [&](std::size_t i) { return flat(kFreehand, i) && flat(kPassive, i) && flat(kActive, i); });
  claim("table2_trend_contrast",
        "table II's contrast 'a trend with speed guidance, none without': both of the above",
        [&](std::size_t i) {
          return decreasing(kPassiveSg, i) && decreasing(kActiveSg, i) && flat(kFreehand, i) &&
                 flat(kPassive, i) && flat(kActive, i);
        });
  auto fig5_decrease = [&](int kind, std::size_t i) { return fig[kind][1][i] < fig[kind][0][i]; };
  auto fig5_learning = [&](int kind, std::size_t i) {
    return fig[kind][0][i] - fig[kind][1][i] > fig[kind][2][i] - fig[kind][3][i];
  };
  claim("fig5_decrease",
        "figure 5: the speed error decreases over the trial after the start-up transient (last "
        "quarter below the quarter after 2 s), constant and sinusoidal profiles",
        [&](std::size_t i) { return fig5_decrease(0, i) && fig5_decrease(1, i); });
  claim("fig5_learning_explains",
        "figure 5: the decrease exceeds that of the same operator with learning_rate 0, both "
        "kinds",
        [&](std::size_t i) { return fig5_learning(0, i) && fig5_learning(1, i); });
  claim("fig5", "figure 5: both of the above", [&](std::size_t i) {
    return fig5_decrease(0, i) && fig5_decrease(1, i) && fig5_learning(0, i) && fig5_learning(1, i);
  });
  claim("table3_err_p", "table III: every fixture condition has a lower Err_p than freehand",
        [&](std::size_t i) {
          for (int c = 1; c < kConditions; ++c) {
            if (!(ep[c][i] < ep[kFreehand][i])) return false;
          }
          return true;
        });
  claim("table3_err_p_half_effect",
        "table III: every fixture condition cuts Err_p by at least half the paper's relative cut",
        [&](std::size_t i) {
          for (int c = 1; c < kConditions; ++c) {
            const double paper = 1.0 - kPaperErrP[c] / kPaperErrP[kFreehand];
            if (!(1.0 - ep[c][i] / ep[kFreehand][i] >= 0.5 * paper)) return false;
          }
          return true;
        });
  claim("table3_err_s",
        "table III: speed guidance lowers Err_s (passive and active, each against itself "
        "without)",
        [&](std::size_t i) {
          return es[kPassiveSg][i] < es[kPassive][i] && es[kActiveSg][i] < es[kActive][i];
        });
  claim("table3_err_s_vs_freehand",
        "table III: with speed guidance both fixtures have a lower Err_s than freehand",
        [&](std::size_t i) {
          return es[kPassiveSg][i] < es[kFreehand][i] && es[kActiveSg][i] < es[kFreehand][i];
        });
  claim("table3_passive_beats_active_sg",
        "table III: with speed guidance the passive fixture has the lower Err_p",
        [&](std::size_t i) { return ep[kPassiveSg][i] < ep[kActiveSg][i]; });

  // Paired comparisons over operators.
  const double none = std::numeric_limits<double>::quiet_NaN();
  auto compare = [&](const char* measure, const std::string& a_name, const std::string& b_name,
                     const std::vector<double>& a, const std::vector<double>& b, double paper) {
    Comparison c;
    c.measure = measure;
    c.a = a_name;
    c.b = b_name;
    c.a_summary = stats::Describe(a);
    c.b_summary = stats::Describe(b);
    double rel = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) rel += 1.0 - a[i] / b[i];
    c.relative_effect = rel / static_cast<double>(a.size());
    c.paper_relative_effect = paper;
    c.wilcoxon = stats::WilcoxonSignedRank(a, b);
    c.cohens_dz = stats::CohensDz(a, b);
    r.comparisons.push_back(c);
  };
  auto paper_ratio = [](const double* table, int a, int b) { return 1.0 - table[a] / table[b]; };
  const std::pair<int, int> t2_pairs[] = {{kPassiveSg, kFreehand},
                                          {kPassiveSg, kPassive},
                                          {kActiveSg, kFreehand},
                                          {kActiveSg, kActive}};
  for (auto [a, b] : t2_pairs) {
    compare("table2", kNames[a], kNames[b], t2[a], t2[b], paper_ratio(kPaperTable2, a, b));
  }
  for (int c = 1; c < kConditions; ++c) {
    compare("err_p", kNames[c], kNames[kFreehand], ep[c], ep[kFreehand],
            paper_ratio(kPaperErrP, c, kFreehand));
  }
  compare("err_p", kNames[kPassiveSg], kNames[kActiveSg], ep[kPassiveSg], ep[kActiveSg],
          paper_ratio(kPaperErrP, kPassiveSg, kActiveSg));
  const std::pair<int, int> es_pairs[] = {{kPassiveSg, kPassive},
                                          {kActiveSg, kActive},
                                          {kPassiveSg, kFreehand},
                                          {kActiveSg, kFreehand}};
  for (auto [a, b] : es_pairs) {
    compare("err_s", kNames[a], kNames[b], es[a], es[b], paper_ratio(kPaperErrS, a, b));
  }
  const char* kinds[2] = {"constant", "sinusoidal"};
  for (int kind = 0; kind < 2; ++kind) {
    const std::string k = kinds[kind];
    compare("fig5", k + " late", k + " settled", fig[kind][1], fig[kind][0], none);
    compare("fig5", k + " late", k + " late, no learning", fig[kind][1], fig[kind][3], none);
    std::vector<double> learner(n), control(n);
    for (std::size_t i = 0; i < n; ++i) {
      learner[i] = fig[kind][1][i] - fig[kind][0][i];
      control[i] = fig[kind][3][i] - fig[kind][2][i];
    }
    // Change (late - settled), m/s: the learner's against the control's (relative: n/a).
    Comparison c;
    c.measure = "fig5_change";
    c.a = k + " change, learning";
    c.b = k + " change, no learning";
    c.a_summary = stats::Describe(learner);
    c.b_summary = stats::Describe(control);
    c.relative_effect = none;
    c.paper_relative_effect = none;
    c.wilcoxon = stats::WilcoxonSignedRank(learner, control);
    c.cohens_dz = stats::CohensDz(learner, control);
    r.comparisons.push_back(c);
  }
  for (int c = 0; c < kConditions; ++c) {
    TrendSummary t;
    t.condition = kNames[c];
    t.slope = stats::Describe(slope[c]);
    for (std::size_t i = 0; i < n; ++i) {
      t.significant_decrease += slope[c][i] < 0 && slope_p[c][i] < alpha;
      t.significant_increase += slope[c][i] > 0 && slope_p[c][i] < alpha;
    }
    t.slopes_vs_zero = stats::WilcoxonSignedRank(slope[c]);
    r.trends.push_back(t);
  }
  // Margins (> 0: the claim holds for that operator, relative units) and their sensitivity.
  std::vector<double> m_order(n), m_sg(n), m_flat(n), m_fig5(n), m_errp(n), m_errs(n);
  for (std::size_t i = 0; i < n; ++i) {
    m_order[i] =
        std::min({1 - t2[kPassiveSg][i] / t2[kFreehand][i], 1 - t2[kPassiveSg][i] / t2[kPassive][i],
                  1 - t2[kActiveSg][i] / t2[kFreehand][i], 1 - t2[kActiveSg][i] / t2[kActive][i]});
    m_sg[i] = -std::max(relative_slope[kPassiveSg][i], relative_slope[kActiveSg][i]);
    m_flat[i] =
        -std::max({std::abs(relative_slope[kFreehand][i]), std::abs(relative_slope[kPassive][i]),
                   std::abs(relative_slope[kActive][i])});
    double f = std::numeric_limits<double>::infinity();
    for (int kind = 0; kind < 2; ++kind) {
      f = std::min(f, ((fig[kind][0][i] - fig[kind][1][i]) - (fig[kind][2][i] - fig[kind][3][i])) /
                          fig[kind][0][i]);
    }
    m_fig5[i] = f;
    double p = std::numeric_limits<double>::infinity();
    for (int c = 1; c < kConditions; ++c) p = std::min(p, 1 - ep[c][i] / ep[kFreehand][i]);
    m_errp[i] = p;
    m_errs[i] =
        std::min(1 - es[kPassiveSg][i] / es[kPassive][i], 1 - es[kActiveSg][i] / es[kActive][i]);
  }
  r.margins = {{"table2_order: min relative cut of the 4 comparisons", m_order},
               {"table2_trend_sg: -(larger relative slope per trial with SG)", m_sg},
               {"table2_no_trend_without: -(largest |relative slope| without SG)", m_flat},
               {"fig5: (decrease - control's decrease) / settled error, worse kind", m_fig5},
               {"table3_err_p: smallest relative Err_p cut against freehand", m_errp},
               {"table3_err_s: smaller relative Err_s cut by speed guidance", m_errs}};
  for (const auto& [name, margin] : r.margins) {
    for (const auto& d : OperatorDistributions()) {
      std::vector<double> values;
      for (const auto& o : r.operators) values.push_back(o.params.*d.field);
      r.sensitivities.push_back({name, d.key, stats::SpearmanRho(values, margin)});
    }
  }
  return r;
}

void WritePopulation(const PopulationResult& r, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create folder '" + dir + "': " + ec.message());
  const std::size_t n = r.operators.size();
  {
    std::ofstream out = OpenOut(dir + "/operators.csv");
    out << "operator";
    for (const auto& d : OperatorDistributions()) out << "," << d.key;
    for (const char* name : kNames) out << ",t2_" << name << "_m2_per_s";
    for (const char* name : kNames) out << ",t2_" << name << "_slope,t2_" << name << "_slope_p";
    for (const char* kind : {"constant", "sinusoidal"}) {
      out << ",fig5_" << kind << "_settled,fig5_" << kind << "_late,fig5_" << kind
          << "_settled_nolearn,fig5_" << kind << "_late_nolearn";
    }
    for (const char* name : kNames) out << ",errp_" << name << "_m";
    for (const char* name : kNames) out << ",errs_" << name << "_m";
    out << ",unfinished,unfinished_far";
    for (const auto& c : r.claims) out << "," << c.id;
    out << "\n";
    out.precision(7);
    for (std::size_t i = 0; i < n; ++i) {
      const OperatorOutcome& o = r.operators[i];
      out << o.index;
      for (const auto& d : OperatorDistributions()) out << "," << o.params.*d.field;
      for (const auto& e : o.table2) out << "," << Mean(e);
      for (const auto& e : o.table2) {
        const stats::SlopeResult s = Trend(e);
        out << "," << s.slope << "," << s.p_two_sided;
      }
      for (bool sinusoidal : {false, true}) {
        const Fig5 l = Figure5(o.discovery, sinusoidal),
                   c = Figure5(o.discovery_control, sinusoidal);
        out << "," << l.settled << "," << l.late << "," << c.settled << "," << c.late;
      }
      for (const auto& e : o.err_p) out << "," << Mean(e);
      for (const auto& e : o.err_s) out << "," << Mean(e);
      out << "," << o.unfinished << "," << o.unfinished_far;
      for (const auto& c : r.claims) out << "," << (c.holds[i] ? 1 : 0);
      out << "\n";
    }
    if (!out) throw std::runtime_error("writing operators.csv failed");
  }
  {
    std::ofstream out = OpenOut(dir + "/claims.csv");
    out << "claim,holds,operators,fraction,wilson95_low,wilson95_high,description\n";
    for (const auto& c : r.claims) {
      out << c.id << "," << c.count << "," << n << "," << static_cast<double>(c.count) / n << ","
          << c.wilson.low << "," << c.wilson.high << ",\"" << c.description << "\"\n";
    }
  }
  {
    std::ofstream out = OpenOut(dir + "/comparisons.csv");
    out << "measure,a,b,a_mean,a_sd,b_mean,b_sd,relative_effect,paper_relative_effect,"
           "wilcoxon_w_plus,wilcoxon_p_two_sided,wilcoxon_p_less,rank_biserial,cohens_dz\n";
    for (const auto& c : r.comparisons) {
      out << c.measure << ",\"" << c.a << "\",\"" << c.b << "\"," << c.a_summary.mean << ","
          << c.a_summary.sd << "," << c.b_summary.mean << "," << c.b_summary.sd << ","
          << c.relative_effect << "," << c.paper_relative_effect << "," << c.wilcoxon.w_plus << ","
          << c.wilcoxon.p_two_sided << "," << c.wilcoxon.p_less << "," << c.wilcoxon.rank_biserial
          << "," << c.cohens_dz << "\n";
    }
  }
  std::ofstream md = OpenOut(dir + "/report.md");
  md << "# Section VI over a population of " << n << " simulated operators\n\n"
     << "Population seed " << r.setup.population_seed << ", " << r.setup.base.trials
     << " trials per condition, speed discovery " << r.setup.discovery_duration
     << " s per trial (early window from " << r.setup.discovery_transient << " s), "
     << r.setup.threads << " threads, " << Fixed(r.seconds, 1) << " s. Each operator's "
     << "parameters are drawn from the ranges below (docs/operator.md); "
     << "each runs table II, figure 5 (with a no-learning control) and table III with its own "
     << "seeds.\n\n## Claims: for how many operators each holds\n\n"
     << "| Claim | Holds | Fraction | 95 % Wilson interval |\n|---|---|---|---|\n";
  for (const auto& c : r.claims) {
    md << "| " << c.id << ": " << c.description << " | " << c.count << "/" << n << " | "
       << Fixed(100.0 * c.count / n, 0) << " % | " << Fixed(100.0 * c.wilson.low, 0) << "-"
       << Fixed(100.0 * c.wilson.high, 0) << " % |\n";
  }
  // Per-condition summaries over operators.
  std::vector<double> t2[kConditions], ep[kConditions], es[kConditions];
  int unfinished = 0, unfinished_far = 0;
  for (const auto& o : r.operators) {
    for (int c = 0; c < kConditions; ++c) {
      t2[c].push_back(Mean(o.table2[c]) * 1e4);
      ep[c].push_back(Mean(o.err_p[c]) * 1e3);
      es[c].push_back(Mean(o.err_s[c]) * 1e3);
    }
    unfinished += o.unfinished;
    unfinished_far += o.unfinished_far;
  }
  md << "\n## Per condition over operators (each operator's mean): median [quartiles], and "
        "mean +- sd (a single diverged trial dominates the latter)\n\n"
     << "| Condition | Table II Err (cm^2/s) | mean +- sd | paper | Err_p (mm) | mean +- sd | "
        "paper | "
        "Err_s (mm) | mean +- sd | paper |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (int c = 0; c < kConditions; ++c) {
    md << "| " << kNames[c] << " | " << MedianIqr(t2[c], 2) << " | "
       << MeanSd(stats::Describe(t2[c]), 1, 2) << " | " << kPaperTable2[c] << " | "
       << MedianIqr(ep[c], 1) << " | " << MeanSd(stats::Describe(ep[c]), 1, 1) << " | "
       << kPaperErrP[c] << " | " << MedianIqr(es[c], 0) << " | "
       << MeanSd(stats::Describe(es[c]), 1, 0) << " | " << kPaperErrS[c] << " |\n";
  }
  md << "\nTrajectory-matching trials that ended before the path did (their Err_p and Err_s "
        "include the rest, as eq. 23 does): "
     << unfinished << " of " << n * kConditions * static_cast<std::size_t>(r.setup.base.trials)
     << "; of them " << unfinished_far
     << " ended more than 1 % of the path short of its end (the rest within 1 %, where "
        "the rest adds at most 1 % of the path's length to Err_s)."
     << "\n\n## The student's path memory over the table III series\n\n"
     << "Its error across the path (HumanOperator::PathMemoryError) at the start of the first "
        "and of the last trial, mm: median [quartiles] over operators. It learns towards where "
        "its hand went.\n\n| Condition | first trial | last trial |\n|---|---|---|\n";
  for (int c = 0; c < kConditions; ++c) {
    std::vector<double> first, last;
    for (const auto& o : r.operators) {
      if (o.memory_error.size() <= static_cast<std::size_t>(c) || o.memory_error[c].empty()) {
        continue;
      }
      first.push_back(o.memory_error[c].front() * 1e3);
      last.push_back(o.memory_error[c].back() * 1e3);
    }
    if (first.empty()) continue;
    md << "| " << kNames[c] << " | " << MedianIqr(first, 1) << " | " << MedianIqr(last, 1)
       << " |\n";
  }
  md << "\n## Paired comparisons over operators (a against b)\n\n"
     << "Relative effect: mean over operators of 1 - a/b; the paper's: 1 - a/b of its table. "
        "Wilcoxon signed-rank (two-sided p), matched-pairs rank-biserial r (negative: a "
        "smaller), Cohen's d_z of a - b.\n\n"
     << "| Measure | a | b | a mean +- sd | b mean +- sd | relative effect | paper | p | r | d_z "
        "|\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& c : r.comparisons) {
    const double scale =
        c.measure == "table2" ? 1e4 : (c.measure.rfind("fig5", 0) == 0 ? 1e3 : 1e3);
    md << "| " << c.measure << " | " << c.a << " | " << c.b << " | "
       << MeanSd(c.a_summary, scale, 2) << " | " << MeanSd(c.b_summary, scale, 2) << " | "
       << (std::isnan(c.relative_effect) ? std::string("-")
                                         : Fixed(100 * c.relative_effect, 0) + " %")
       << " | "
       << (std::isnan(c.paper_relative_effect) ? std::string("-")
                                               : Fixed(100 * c.paper_relative_effect, 0) + " %")
       << " | " << PValue(c.wilcoxon.p_two_sided) << " | " << Fixed(c.wilcoxon.rank_biserial, 2)
       << " | " << Fixed(c.cohens_dz, 2) << " |\n";
  }
  md << "\nUnits: table2 cm^2/s, err_p and err_s mm, fig5 mm/s.\n\n"
     << "## Trend over the series (table II): OLS slope per operator over trials 1.."
     << r.setup.base.trials << "\n\n"
     << "| Condition | slope mean +- sd (cm^2/s per trial) | significant decrease | significant "
        "increase | Wilcoxon of the slopes against 0, p |\n|---|---|---|---|---|\n";
  for (const auto& t : r.trends) {
    md << "| " << t.condition << " | " << MeanSd(t.slope, 1e4, 3) << " | " << t.significant_decrease
       << "/" << n << " | " << t.significant_increase << "/" << n << " | "
       << PValue(t.slopes_vs_zero.p_two_sided) << " |\n";
  }
  md << "\n## Sensitivity: Spearman rho between each drawn parameter and each claim's margin\n\n"
        "The three parameters with the largest |rho| per margin (positive rho: a larger value "
        "helps the claim).\n\n| Margin | parameters (rho) |\n|---|---|\n";
  for (const auto& [name, margin] : r.margins) {
    std::vector<Sensitivity> s;
    for (const auto& x : r.sensitivities) {
      if (x.margin == name) s.push_back(x);
    }
    std::sort(s.begin(), s.end(), [](const Sensitivity& a, const Sensitivity& b) {
      return std::abs(a.rho) > std::abs(b.rho);
    });
    md << "| " << name << " (median "
       << Fixed(
              100.0 *
                  [&] {
                    std::vector<double> m = margin;
                    std::nth_element(m.begin(), m.begin() + static_cast<long>(m.size() / 2),
                                     m.end());
                    return m[m.size() / 2];
                  }(),
              1)
       << " %) | ";
    for (std::size_t k = 0; k < std::min<std::size_t>(3, s.size()); ++k) {
      md << (k ? ", " : "") << s[k].parameter << " (" << Fixed(s[k].rho, 2) << ")";
    }
    md << " |\n";
  }
  md << "\n## Parameter ranges drawn\n\n| Parameter | Shape | Range | Source "
        "|\n|---|---|---|---|\n";
  for (const auto& d : OperatorDistributions()) {
    md << "| " << d.key << " | " << (d.shape == Shape::kUniform ? "uniform" : "log-uniform")
       << " | " << d.low << " - " << d.high << " | " << d.source << " |\n";
  }
  if (!md) throw std::runtime_error("writing report.md failed");
}

}  // namespace teleop::sim

// Closest-point queries c(T, x) (paper eq. 4, section VI.C): cost per query.
//
// Polylines: a long smooth 3-D spiral (radius 0.05 m, pitch 0.02 m) sampled every 1 mm, with
// 1e2, 1e4 and 1e6 samples. Goals: windowed <= 300 ns at any length (cost independent of the
// number of samples), global <= 5 us at 1e6 samples (sub-linear, bounding-volume hierarchy).
// Query points are random with a fixed seed and precomputed; windowed queries walk along the
// curve and use the previous answer as the hint, as the 1 kHz loop does. Random global queries
// at 1e6 samples jump across ~80 MB of samples and hierarchy and pay cache misses; the walk
// variant shows the search's own growth with warm caches.

#include <teleop/core/constants.hpp>
#include <teleop/core/curve.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <map>
#include <memory>
#include <random>
#include <vector>

namespace {

using teleop::core::Circle;
using teleop::core::Curve;
using teleop::core::CurvePoint;
using teleop::core::Helix;
using teleop::core::LineSegment;
using teleop::core::Polyline;
using teleop::core::Vec3;

constexpr unsigned kSeed = 7u;
constexpr std::size_t kQueryCount = 4096;  // Power of two: index with a mask.
constexpr double kSampleSpacing = 0.001;   // m between samples.
constexpr double kSpiralRadius = 0.05;     // m.
constexpr double kSpiralPitch = 0.02;      // m per turn.
constexpr double kNearDistance = 0.005;    // m: query points within this box of the curve.
constexpr double kWalkStep = 0.0005;       // m of arc between consecutive windowed queries.
constexpr double kWindowLength = 0.02;     // m of arc either side of the hint.

Vec3 RandomOffset(std::mt19937& rng, double half_width) {
  std::uniform_real_distribution<double> offset(-half_width, half_width);
  return Vec3(offset(rng), offset(rng), offset(rng));
}

/// Spiral about the x axis with constant 1 mm sample spacing, and its precomputed queries.
struct SpiralCase {
  explicit SpiralCase(std::size_t sample_count)
      : helix(Vec3::Zero(), Vec3::UnitX(), kSpiralRadius, kSpiralPitch,
              (sample_count - 1) * kSampleSpacing /
                  std::hypot(teleop::core::kTwoPi * kSpiralRadius, kSpiralPitch)),
        polyline(Samples(helix, sample_count)) {
    std::mt19937 rng(kSeed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (std::size_t i = 0; i < kQueryCount; ++i) {
      near_queries.push_back(polyline.Position(unit(rng)) + RandomOffset(rng, kNearDistance));
    }
    // A walk along the curve: start somewhere in the first half, advance kWalkStep per query
    // (bounded by the curve's end for the short polylines).
    walk_start = 0.5 * unit(rng);
    const double step = std::min(kWalkStep / polyline.Length(),
                                 (1.0 - walk_start) / static_cast<double>(kQueryCount));
    for (std::size_t i = 0; i < kQueryCount; ++i) {
      const double s = walk_start + step * static_cast<double>(i);
      walk_queries.push_back(polyline.Position(s) + RandomOffset(rng, 0.4 * kNearDistance));
    }
  }

  static std::vector<Vec3> Samples(const Helix& helix, std::size_t count) {
    std::vector<Vec3> samples;
    samples.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
      samples.push_back(helix.Position(static_cast<double>(i) / static_cast<double>(count - 1)));
    }
    return samples;
  }

  Helix helix;
  Polyline polyline;
  std::vector<Vec3> near_queries;
  std::vector<Vec3> walk_queries;
  double walk_start = 0.0;
};

/// Built once per size (the 1e6 case takes a while) and shared by every benchmark.
const SpiralCase& Spiral(std::size_t sample_count) {
  static std::map<std::size_t, std::unique_ptr<SpiralCase>> cases;
  std::unique_ptr<SpiralCase>& entry = cases[sample_count];
  if (!entry) entry = std::make_unique<SpiralCase>(sample_count);
  return *entry;
}

void PolylineClosestGlobal(benchmark::State& state) {
  const SpiralCase& spiral = Spiral(static_cast<std::size_t>(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    const CurvePoint point = spiral.polyline.Closest(spiral.near_queries[i]);
    benchmark::DoNotOptimize(point);
    i = (i + 1) & (kQueryCount - 1);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["segments"] = static_cast<double>(spiral.polyline.SegmentCount());
}

/// Global search on the walk: consecutive queries are close, so the hierarchy's top stays in
/// cache and the cost shows the search's own growth with the number of samples.
void PolylineClosestGlobalWalk(benchmark::State& state) {
  const SpiralCase& spiral = Spiral(static_cast<std::size_t>(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    const CurvePoint point = spiral.polyline.Closest(spiral.walk_queries[i]);
    benchmark::DoNotOptimize(point);
    i = (i + 1) & (kQueryCount - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

void PolylineClosestInWindow(benchmark::State& state) {
  const SpiralCase& spiral = Spiral(static_cast<std::size_t>(state.range(0)));
  std::size_t i = 0;
  double hint = spiral.walk_start;
  for (auto _ : state) {
    const CurvePoint point =
        spiral.polyline.ClosestInWindow(spiral.walk_queries[i], hint, kWindowLength);
    benchmark::DoNotOptimize(point);
    hint = point.s;
    i = (i + 1) & (kQueryCount - 1);
    if (i == 0) hint = spiral.walk_start;  // The walk restarts.
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["segments"] = static_cast<double>(spiral.polyline.SegmentCount());
}

/// The same windowed query through the Curve variant (the guidance field's entry point).
void CurveClosestInWindowPolyline(benchmark::State& state) {
  const SpiralCase& spiral = Spiral(static_cast<std::size_t>(state.range(0)));
  const Curve curve = spiral.polyline;
  std::size_t i = 0;
  double hint = spiral.walk_start;
  for (auto _ : state) {
    const CurvePoint point = curve.ClosestInWindow(spiral.walk_queries[i], hint, kWindowLength);
    benchmark::DoNotOptimize(point);
    hint = point.s;
    i = (i + 1) & (kQueryCount - 1);
    if (i == 0) hint = spiral.walk_start;
  }
  state.SetItemsProcessed(state.iterations());
}

/// Queries near a curve given by its Position(s).
template <typename CurveType>
std::vector<Vec3> NearQueries(const CurveType& curve, double half_width) {
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Vec3> queries;
  for (std::size_t i = 0; i < kQueryCount; ++i) {
    queries.push_back(curve.Position(unit(rng)) + RandomOffset(rng, half_width));
  }
  return queries;
}

void LineSegmentClosest(benchmark::State& state) {
  const LineSegment segment(Vec3(0.1, -0.2, 0.3), Vec3(0.4, 0.1, 0.0));
  const std::vector<Vec3> queries = NearQueries(segment, 0.05);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(segment.Closest(queries[i]));
    i = (i + 1) & (kQueryCount - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

void CircleClosest(benchmark::State& state) {
  const Circle circle(Vec3(0.1, 0.0, 0.2), Vec3(0.0, 1.0, 1.0), 0.1);
  const std::vector<Vec3> queries = NearQueries(circle, 0.05);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(circle.Closest(queries[i]));
    i = (i + 1) & (kQueryCount - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

/// A helix of 10 turns, radius 0.05 m, pitch 0.02 m; queries within 5 mm (range 0) or anywhere
/// within 0.1 m of the curve (range 1: more turns compete).
void HelixClosest(benchmark::State& state) {
  const Helix helix(Vec3::Zero(), Vec3::UnitX(), kSpiralRadius, kSpiralPitch, 10.0);
  const std::vector<Vec3> queries = NearQueries(helix, state.range(0) == 0 ? 0.005 : 0.1);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(helix.Closest(queries[i]));
    i = (i + 1) & (kQueryCount - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

void HelixClosestInWindow(benchmark::State& state) {
  const Helix helix(Vec3::Zero(), Vec3::UnitX(), kSpiralRadius, kSpiralPitch, 10.0);
  const std::vector<Vec3> queries = NearQueries(helix, 0.005);
  std::size_t i = 0;
  for (auto _ : state) {
    // Hint at the true parameter's neighbourhood: the query's own closest turn.
    const CurvePoint point = helix.ClosestInWindow(queries[i], 0.5, 0.1);
    benchmark::DoNotOptimize(point);
    i = (i + 1) & (kQueryCount - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(PolylineClosestGlobal)->Arg(100)->Arg(10000)->Arg(1000000);
BENCHMARK(PolylineClosestGlobalWalk)->Arg(100)->Arg(10000)->Arg(1000000);
BENCHMARK(PolylineClosestInWindow)->Arg(100)->Arg(10000)->Arg(1000000);
BENCHMARK(CurveClosestInWindowPolyline)->Arg(10000);
BENCHMARK(LineSegmentClosest);
BENCHMARK(CircleClosest);
BENCHMARK(HelixClosest)->Arg(0)->Arg(1);
BENCHMARK(HelixClosestInWindow);

}  // namespace

BENCHMARK_MAIN();

// Tests of the guidance curves T(s) (paper eq. 1-2) and the closest-point map c(T, x) (eq. 4):
// analytic geometry, finite differences, brute force against the fast searches (global and
// windowed, section VI.C), every construction error, and a no-allocation check of the queries.

#include <teleop/core/constants.hpp>
#include <teleop/core/curve.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <string>
#include <vector>

// ---------------------------------------------------------------------------------------------
// Counting replacements of the global allocation functions: every operator new of this test
// program increments g_allocation_count.

namespace {
std::atomic<std::size_t> g_allocation_count{0};

void* CountedAllocate(std::size_t size) {
  g_allocation_count.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}

void* CountedAllocateAligned(std::size_t size, std::align_val_t alignment) {
  g_allocation_count.fetch_add(1, std::memory_order_relaxed);
  const auto align = static_cast<std::size_t>(alignment);
  const std::size_t rounded = std::max(align, (size + align - 1) / align * align);
  return std::aligned_alloc(align, rounded);
}

// Out of line so that GCC's -Wmismatched-new-delete does not pair the malloc inside the
// replaced operator new with the free inside the replaced operator delete.
[[gnu::noinline]] void Release(void* pointer) noexcept { std::free(pointer); }

void* ThrowIfNull(void* pointer) {
  if (pointer == nullptr) throw std::bad_alloc();
  return pointer;
}
}  // namespace

void* operator new(std::size_t size) { return ThrowIfNull(CountedAllocate(size)); }
void* operator new[](std::size_t size) { return ThrowIfNull(CountedAllocate(size)); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return CountedAllocate(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return CountedAllocate(size);
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  return ThrowIfNull(CountedAllocateAligned(size, alignment));
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  return ThrowIfNull(CountedAllocateAligned(size, alignment));
}
void* operator new(std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  return CountedAllocateAligned(size, alignment);
}
void* operator new[](std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  return CountedAllocateAligned(size, alignment);
}
void operator delete(void* pointer) noexcept { Release(pointer); }
void operator delete[](void* pointer) noexcept { Release(pointer); }
void operator delete(void* pointer, std::size_t) noexcept { Release(pointer); }
void operator delete[](void* pointer, std::size_t) noexcept { Release(pointer); }
void operator delete(void* pointer, const std::nothrow_t&) noexcept { Release(pointer); }
void operator delete[](void* pointer, const std::nothrow_t&) noexcept { Release(pointer); }
void operator delete(void* pointer, std::align_val_t) noexcept { Release(pointer); }
void operator delete[](void* pointer, std::align_val_t) noexcept { Release(pointer); }
void operator delete(void* pointer, std::size_t, std::align_val_t) noexcept { Release(pointer); }
void operator delete[](void* pointer, std::size_t, std::align_val_t) noexcept { Release(pointer); }
void operator delete(void* pointer, std::align_val_t, const std::nothrow_t&) noexcept {
  Release(pointer);
}
void operator delete[](void* pointer, std::align_val_t, const std::nothrow_t&) noexcept {
  Release(pointer);
}

namespace teleop::core {
namespace {

using teleop::core::kPi;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr unsigned kSeed = 20240611u;
constexpr int kRandomQueries = 2000;

// ------------------------------------------------------------------------------- helpers

Vec3 RandomPoint(std::mt19937& rng, const Vec3& lower, const Vec3& upper) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Vec3 point;
  for (int i = 0; i < 3; ++i) point[i] = lower[i] + unit(rng) * (upper[i] - lower[i]);
  return point;
}

/// Random query: half uniformly in an enlarged bounding box of `samples`, half within `near`
/// metres of a random sample.
Vec3 RandomQuery(std::mt19937& rng, const std::vector<Vec3>& samples, double near) {
  Vec3 lower = samples.front();
  Vec3 upper = samples.front();
  for (const Vec3& sample : samples) {
    lower = lower.cwiseMin(sample);
    upper = upper.cwiseMax(sample);
  }
  const Vec3 margin = Vec3::Constant(0.25 * (upper - lower).norm() + near);
  if (std::uniform_int_distribution<int>(0, 1)(rng) == 0) {
    return RandomPoint(rng, lower - margin, upper + margin);
  }
  const std::size_t index = std::uniform_int_distribution<std::size_t>(0, samples.size() - 1)(rng);
  return samples[index] + RandomPoint(rng, Vec3::Constant(-near), Vec3::Constant(near));
}

/// Dense samples of a curve: positions at s = i / (count - 1).
std::vector<Vec3> DenseSamples(const Curve& curve, int count) {
  std::vector<Vec3> positions;
  positions.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) positions.push_back(curve.Position(i / (count - 1.0)));
  return positions;
}

/// Reference minimum distance (m) from x to the curve over s in [s_min, s_max], found without
/// the code under test: the nearest of the dense samples in that range, refined by golden-section
/// search over the neighbouring sample intervals.
double ReferenceDistance(const Curve& curve, const std::vector<Vec3>& dense, double s_min,
                         double s_max, const Vec3& x) {
  const double count = static_cast<double>(dense.size());
  std::size_t best = dense.size();
  double best_distance = kInf;
  for (std::size_t i = 0; i < dense.size(); ++i) {
    const double s = static_cast<double>(i) / (count - 1.0);
    if (s < s_min || s > s_max) continue;
    const double distance = (dense[i] - x).norm();
    if (distance < best_distance) {
      best_distance = distance;
      best = i;
    }
  }
  // The ends of the range are candidates too (the range need not fall on samples).
  for (const double s : {s_min, s_max}) {
    const double distance = (curve.Position(s) - x).norm();
    if (distance < best_distance) {
      best_distance = distance;
      best = dense.size();
    }
  }
  if (best == dense.size()) return best_distance;
  const double step = 1.0 / (count - 1.0);
  const double centre = static_cast<double>(best) * step;
  double low = std::max(s_min, centre - step);
  double high = std::min(s_max, centre + step);
  const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int iteration = 0; iteration < 80; ++iteration) {
    const double a = high - golden * (high - low);
    const double b = low + golden * (high - low);
    if ((curve.Position(a) - x).norm() < (curve.Position(b) - x).norm()) {
      high = b;
    } else {
      low = a;
    }
  }
  return std::min(best_distance, (curve.Position(0.5 * (low + high)) - x).norm());
}

/// Distance from x to the segment [a, b], written independently of curve.cpp.
double PointSegmentDistance(const Vec3& a, const Vec3& b, const Vec3& x) {
  const Vec3 ab = b - a;
  double t = (x - a).dot(ab) / ab.squaredNorm();
  t = std::min(1.0, std::max(0.0, t));
  const Vec3 nearest = a + t * ab;
  return (x - nearest).norm();
}

/// Arc-length interval [start, end] (m) of segment j of a polyline.
void SegmentArc(const Polyline& polyline, std::size_t j, double& start, double& end) {
  const double length = polyline.Length();
  start = polyline.SampleParameter(j) * length;
  end = (j + 1 < polyline.SegmentCount() ? polyline.SampleParameter(j + 1) : 1.0) * length;
}

/// Brute-force minimum distance over the segments whose arc-length interval intersects
/// [s_hint L - w, s_hint L + w] (across the seam for closed polylines); w = inf for all.
double PolylineReference(const Polyline& polyline, const Vec3& x, double s_hint, double w) {
  const std::vector<Vec3>& samples = polyline.samples();
  const double length = polyline.Length();
  const double hint_arc = s_hint * length;
  double best = kInf;
  for (std::size_t j = 0; j < polyline.SegmentCount(); ++j) {
    double start = 0.0;
    double end = 0.0;
    SegmentArc(polyline, j, start, end);
    bool inside = false;
    for (const double shift : {-length, 0.0, length}) {
      if (shift != 0.0 && !polyline.IsClosed()) continue;
      inside = inside || (start + shift <= hint_arc + w && end + shift >= hint_arc - w);
    }
    if (!inside) continue;
    const Vec3& a = samples[j];
    const Vec3& b = samples[(j + 1) % samples.size()];
    best = std::min(best, PointSegmentDistance(a, b, x));
  }
  return best;
}

/// |a - b| in s, the short way round for closed curves.
double ParameterGap(double a, double b, bool closed) {
  const double gap = std::abs(a - b);
  return closed ? std::min(gap, 1.0 - gap) : gap;
}

/// A query result must be a point of the curve: s in range, position T(s), unit tangent equal to
/// Tangent(s) and distance |T(s) - x|.
::testing::AssertionResult IsConsistent(const Curve& curve, const CurvePoint& point,
                                        const Vec3& x) {
  const double s_end = curve.IsClosed() ? 1.0 : std::nextafter(1.0, 2.0);
  if (!(point.s >= 0.0 && point.s < s_end)) {
    return ::testing::AssertionFailure() << "s = " << point.s << " out of range";
  }
  const double position_error = (point.position - curve.Position(point.s)).norm();
  if (!(position_error <= 1e-9 * (1.0 + curve.Length()))) {
    return ::testing::AssertionFailure() << "position differs from T(s) by " << position_error;
  }
  const double tangent_error = (point.tangent - curve.Tangent(point.s)).norm();
  if (!(tangent_error <= 1e-9)) {
    return ::testing::AssertionFailure() << "tangent differs from Tangent(s) by " << tangent_error;
  }
  const double distance_error = std::abs(point.distance - (point.position - x).norm());
  if (!(distance_error <= 1e-12)) {
    return ::testing::AssertionFailure()
           << "distance differs from |T(s) - x| by " << distance_error;
  }
  return ::testing::AssertionSuccess();
}

/// Message of the ParameterError thrown by `make`, or "" when nothing is thrown.
template <typename Make>
std::string ConstructionError(Make make) {
  try {
    make();
  } catch (const ParameterError& error) {
    return error.what();
  }
  return "";
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

Helix MakeHelixA() { return Helix(Vec3::Zero(), Vec3::UnitZ(), 0.1, 0.05, 3.5); }
/// Tightly wound (pitch << radius): the distance has many local minima.
Helix MakeHelixTight() {
  return Helix(Vec3(0.3, -0.2, 0.1), Vec3(1.0, 1.0, 0.0), 0.2, 0.01, 6.0, Vec3::UnitZ());
}
/// Stretched (pitch >> radius), left-handed (negative pitch).
Helix MakeHelixStretched() {
  return Helix(Vec3(-1.0, 0.5, 0.0), Vec3(0.0, 1.0, 2.0), 0.05, -0.5, 2.25);
}

/// Helix samples as a polyline: constant spacing, spiral about `axis`.
std::vector<Vec3> SpiralSamples(const Helix& helix, int count) {
  std::vector<Vec3> samples;
  for (int i = 0; i < count; ++i) samples.push_back(helix.Position(i / (count - 1.0)));
  return samples;
}

/// Figure eight (lemniscate of Gerono) in the xy plane, closed; branches cross at right angles
/// at the origin, at t = pi / 2 and t = 3 pi / 2.
std::vector<Vec3> FigureEightSamples(int count) {
  std::vector<Vec3> samples;
  for (int i = 0; i < count; ++i) {
    const double t = 2.0 * kPi * i / count;
    samples.emplace_back(std::cos(t), 0.5 * std::sin(2.0 * t), 0.0);
  }
  return samples;
}

std::vector<Vec3> RandomWalkSamples(std::mt19937& rng, int count) {
  std::vector<Vec3> samples;
  for (int i = 0; i < count; ++i) {
    samples.push_back(RandomPoint(rng, Vec3::Constant(-1.0), Vec3::Constant(1.0)));
  }
  return samples;
}

// ------------------------------------------------------------------- analytic geometry

TEST(LineSegmentTest, PositionTangentLengthAreAnalytic) {
  const LineSegment segment(Vec3(1.0, 2.0, 3.0), Vec3(4.0, 6.0, 3.0));
  EXPECT_DOUBLE_EQ(segment.Length(), 5.0);
  EXPECT_FALSE(segment.IsClosed());
  EXPECT_TRUE(segment.Position(0.0).isApprox(Vec3(1.0, 2.0, 3.0)));
  EXPECT_TRUE(segment.Position(0.5).isApprox(Vec3(2.5, 4.0, 3.0)));
  EXPECT_TRUE(segment.Position(1.0).isApprox(Vec3(4.0, 6.0, 3.0)));
  EXPECT_TRUE(segment.Tangent(0.3).isApprox(Vec3(0.6, 0.8, 0.0)));
  // Parameters outside [0, 1] are clamped.
  EXPECT_TRUE(segment.Position(-2.0).isApprox(segment.Position(0.0)));
  EXPECT_TRUE(segment.Position(7.0).isApprox(segment.Position(1.0)));
}

TEST(CircleTest, PositionTangentLengthAreAnalytic) {
  // Reference (1, 0, 1) projects on the plane z = const to +x.
  const Circle circle(Vec3(1.0, 2.0, 3.0), Vec3(0.0, 0.0, 5.0), 2.0, Vec3(1.0, 0.0, 1.0));
  EXPECT_NEAR(circle.Length(), 4.0 * kPi, 1e-12);
  EXPECT_TRUE(circle.IsClosed());
  EXPECT_TRUE(circle.Position(0.0).isApprox(Vec3(3.0, 2.0, 3.0)));
  EXPECT_TRUE(circle.Position(0.25).isApprox(Vec3(1.0, 4.0, 3.0)));  // Counter-clockwise about z.
  EXPECT_TRUE(circle.Position(0.5).isApprox(Vec3(-1.0, 2.0, 3.0)));
  EXPECT_TRUE(circle.Position(1.0).isApprox(circle.Position(0.0)));  // T(0) = T(1).
  EXPECT_TRUE(circle.Position(1.25).isApprox(circle.Position(0.25)));
  EXPECT_TRUE(circle.Tangent(0.0).isApprox(Vec3(0.0, 1.0, 0.0)));
  EXPECT_TRUE(circle.Tangent(0.25).isApprox(Vec3(-1.0, 0.0, 0.0)));
  EXPECT_TRUE(circle.normal().isApprox(Vec3::UnitZ()));
}

TEST(CircleTest, ReferenceZeroOrParallelGivesAPerpendicularStart) {
  for (const Vec3& reference : {Vec3(Vec3::Zero()), Vec3(0.0, 3.0, 3.0)}) {
    const Circle circle(Vec3(0.5, 0.0, 0.0), Vec3(0.0, 1.0, 1.0), 0.3, reference);
    const Vec3 start = circle.Position(0.0) - circle.centre();
    EXPECT_NEAR(start.norm(), 0.3, 1e-12);
    EXPECT_NEAR(start.dot(circle.normal()), 0.0, 1e-12);
  }
}

TEST(HelixTest, PositionTangentLengthAreAnalytic) {
  const double radius = 1.0;
  const double pitch = 0.5;
  const double turns = 2.0;
  const Helix helix(Vec3::Zero(), Vec3::UnitZ(), radius, pitch, turns, Vec3::UnitX());
  EXPECT_NEAR(helix.Length(), turns * std::sqrt(std::pow(2.0 * kPi * radius, 2) + pitch * pitch),
              1e-12);
  EXPECT_FALSE(helix.IsClosed());
  EXPECT_TRUE(helix.Position(0.0).isApprox(Vec3(1.0, 0.0, 0.0)));
  // theta = 2 pi turns s = pi / 2 at s = 1/8, height pitch * turns * s = 0.125 m.
  EXPECT_TRUE(helix.Position(0.125).isApprox(Vec3(0.0, 1.0, 0.125)));
  EXPECT_TRUE(helix.Position(0.5).isApprox(Vec3(1.0, 0.0, 0.5)));
  EXPECT_TRUE(helix.Position(1.0).isApprox(Vec3(1.0, 0.0, 1.0)));
  const double rise = pitch / (2.0 * kPi);
  EXPECT_TRUE(helix.Tangent(0.0).isApprox(Vec3(0.0, radius, rise).normalized()));

  const Helix left_handed(Vec3::Zero(), Vec3::UnitZ(), radius, -pitch, turns, Vec3::UnitX());
  EXPECT_TRUE(left_handed.Position(0.5).isApprox(Vec3(1.0, 0.0, -0.5)));
  EXPECT_NEAR(left_handed.Length(), helix.Length(), 1e-12);
}

TEST(PolylineTest, LengthAndParametersAreArcLength) {
  const Polyline open({Vec3(0.0, 0.0, 0.0), Vec3(3.0, 0.0, 0.0), Vec3(3.0, 4.0, 0.0)});
  EXPECT_DOUBLE_EQ(open.Length(), 7.0);
  EXPECT_EQ(open.SegmentCount(), 2u);
  EXPECT_DOUBLE_EQ(open.SampleParameter(0), 0.0);
  EXPECT_DOUBLE_EQ(open.SampleParameter(1), 3.0 / 7.0);
  EXPECT_DOUBLE_EQ(open.SampleParameter(2), 1.0);
  EXPECT_TRUE(open.Position(5.0 / 7.0).isApprox(Vec3(3.0, 2.0, 0.0)));
  EXPECT_TRUE(open.Position(1.0).isApprox(Vec3(3.0, 4.0, 0.0)));
  EXPECT_TRUE(open.Tangent(0.2).isApprox(Vec3::UnitX()));
  EXPECT_TRUE(open.Tangent(0.9).isApprox(Vec3::UnitY()));
  EXPECT_TRUE(open.Tangent(1.0).isApprox(Vec3::UnitY()));

  const Polyline closed({Vec3(0.0, 0.0, 0.0), Vec3(3.0, 0.0, 0.0), Vec3(3.0, 4.0, 0.0)}, true);
  EXPECT_TRUE(closed.IsClosed());
  EXPECT_DOUBLE_EQ(closed.Length(), 12.0);
  EXPECT_EQ(closed.SegmentCount(), 3u);
  EXPECT_TRUE(closed.Position(1.0).isApprox(closed.Position(0.0)));
  EXPECT_TRUE(
      closed.Position(10.0 / 12.0).isApprox(Vec3(1.2, 1.6, 0.0)));  // 3 m into the 5 m side.
  EXPECT_TRUE(closed.Tangent(0.99).isApprox(Vec3(-0.6, -0.8, 0.0)));
}

TEST(PolylineTest, ClosedPolylineDropsALastSampleEqualToTheFirst) {
  const Polyline closed(
      {Vec3(0.0, 0.0, 0.0), Vec3(1.0, 0.0, 0.0), Vec3(1.0, 1.0, 0.0), Vec3(0.0, 0.0, 0.0)}, true);
  EXPECT_EQ(closed.samples().size(), 3u);
  EXPECT_EQ(closed.SegmentCount(), 3u);
  EXPECT_NEAR(closed.Length(), 2.0 + std::sqrt(2.0), 1e-12);
}

TEST(CurveTest, TangentEqualsFiniteDifferenceOfPosition) {
  // dT/ds = Length() * unit tangent (eq. 1-2, s proportional to arc length).
  const std::vector<Curve> curves = {
      LineSegment(Vec3(0.1, 0.2, 0.3), Vec3(-1.0, 2.0, 0.5)),
      Circle(Vec3(1.0, 0.0, 0.0), Vec3(1.0, 2.0, 3.0), 0.7),
      MakeHelixA(),
      MakeHelixTight(),
      MakeHelixStretched(),
  };
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> parameter(0.01, 0.99);
  const double h = 1e-6;
  for (const Curve& curve : curves) {
    for (int i = 0; i < 200; ++i) {
      const double s = parameter(rng);
      const Vec3 difference = (curve.Position(s + h) - curve.Position(s - h)) / (2.0 * h);
      const Vec3 expected = curve.Length() * curve.Tangent(s);
      ASSERT_LE((difference - expected).norm(), 1e-6 * curve.Length()) << "s = " << s;
      ASSERT_NEAR(curve.Tangent(s).norm(), 1.0, 1e-12);
    }
  }
  // Polyline: inside each segment (the tangent jumps at samples).
  std::mt19937 walk_rng(kSeed);
  const Polyline polyline(RandomWalkSamples(walk_rng, 50));
  for (std::size_t j = 0; j < polyline.SegmentCount(); ++j) {
    const double s = 0.5 * (polyline.SampleParameter(j) + polyline.SampleParameter(j + 1));
    const Vec3 difference = (polyline.Position(s + h) - polyline.Position(s - h)) / (2.0 * h);
    ASSERT_LE((difference - polyline.Length() * polyline.Tangent(s)).norm(),
              1e-6 * polyline.Length());
  }
}

// ------------------------------------------------------------ closest point: brute force

/// Global and windowed closest points of `curve` against the dense-sampling reference.
void ExpectMatchesDenseReference(const Curve& curve, int dense_count) {
  std::mt19937 rng(kSeed);
  const std::vector<Vec3> dense = DenseSamples(curve, dense_count);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < kRandomQueries; ++i) {
    const Vec3 x = RandomQuery(rng, dense, 0.05);
    const CurvePoint global = curve.Closest(x);
    ASSERT_TRUE(IsConsistent(curve, global, x)) << "query " << i;
    const double reference = ReferenceDistance(curve, dense, 0.0, 1.0, x);
    ASSERT_LE(global.distance, reference + 1e-9) << "query " << i << " x " << x.transpose();

    const double s_hint = unit(rng);
    const double window = curve.Length() * (0.01 + 0.3 * unit(rng));
    const CurvePoint windowed = curve.ClosestInWindow(x, s_hint, window);
    ASSERT_TRUE(IsConsistent(curve, windowed, x)) << "query " << i;
    if (std::holds_alternative<Helix>(curve.variant())) {
      const double s_min = std::max(0.0, s_hint - window / curve.Length());
      const double s_max = std::min(1.0, s_hint + window / curve.Length());
      ASSERT_GE(windowed.s, s_min - 1e-12) << "query " << i;
      ASSERT_LE(windowed.s, s_max + 1e-12) << "query " << i;
      const double windowed_reference = ReferenceDistance(curve, dense, s_min, s_max, x);
      ASSERT_LE(windowed.distance, windowed_reference + 1e-9) << "query " << i;
    } else {
      // Segment and circle cannot self-intersect: the window is ignored.
      ASSERT_EQ(windowed.s, global.s);
    }
  }
}

TEST(LineSegmentTest, ClosestMatchesBruteForce) {
  ExpectMatchesDenseReference(LineSegment(Vec3(0.1, 0.2, 0.3), Vec3(-1.0, 2.0, 0.5)), 4001);
}

TEST(CircleTest, ClosestMatchesBruteForce) {
  ExpectMatchesDenseReference(Circle(Vec3(1.0, 0.0, 0.0), Vec3(1.0, 2.0, 3.0), 0.7), 8001);
}

TEST(CircleTest, PointOnTheAxisGivesParameterZero) {
  const Circle circle(Vec3(1.0, 0.0, 0.0), Vec3::UnitZ(), 0.7);
  EXPECT_EQ(circle.Closest(circle.centre()).s, 0.0);
  EXPECT_EQ(circle.Closest(circle.centre() + Vec3(0.0, 0.0, 2.0)).s, 0.0);
  EXPECT_NEAR(circle.Closest(circle.centre()).distance, 0.7, 1e-12);
}

TEST(HelixTest, ClosestMatchesBruteForce) { ExpectMatchesDenseReference(MakeHelixA(), 14001); }

TEST(HelixTest, TightHelixClosestMatchesBruteForce) {
  // Many turns close together: a local search would stop on the wrong turn.
  ExpectMatchesDenseReference(MakeHelixTight(), 24001);
}

TEST(HelixTest, StretchedLeftHandedHelixClosestMatchesBruteForce) {
  ExpectMatchesDenseReference(MakeHelixStretched(), 9001);
}

TEST(HelixTest, ExtremePitchesGiveTheGlobalMinimum) {
  // Pitch 1e-300 m: the heights of all turns coincide in floating point (no useful axial bound);
  // pitch 1e3 m: one turn spans a kilometre.
  for (const double pitch : {1e-300, 1e3}) {
    const Curve helix = Helix(Vec3(0.1, 0.2, 0.3), Vec3::UnitY(), 0.2, pitch, 5.0);
    const std::vector<Vec3> dense = DenseSamples(helix, 20001);
    std::mt19937 rng(kSeed);
    for (int i = 0; i < 200; ++i) {
      const Vec3 x = RandomQuery(rng, dense, 0.05);
      const CurvePoint point = helix.Closest(x);
      ASSERT_TRUE(IsConsistent(helix, point, x)) << "pitch " << pitch << " query " << i;
      ASSERT_LE(point.distance, ReferenceDistance(helix, dense, 0.0, 1.0, x) + 1e-9)
          << "pitch " << pitch << " query " << i;
    }
  }
}

TEST(HelixTest, PointsOnTheAxisAndOnTheCurve) {
  const Helix helix = MakeHelixA();
  for (int i = 0; i <= 20; ++i) {
    const double s = i / 20.0;
    const CurvePoint on_curve = helix.Closest(helix.Position(s));
    EXPECT_NEAR(on_curve.distance, 0.0, 1e-12);
    EXPECT_NEAR(on_curve.s, s, 1e-9);
    // On the axis, at the height of T(s): every point of that turn is at >= radius.
    const Vec3 on_axis(0.0, 0.0, 0.05 * 3.5 * s);
    EXPECT_NEAR(helix.Closest(on_axis).distance, 0.1, 1e-9);
  }
}

/// Global and windowed polyline searches against per-segment brute force.
void ExpectPolylineMatchesBruteForce(const Polyline& polyline, double near) {
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Curve curve = polyline;
  for (int i = 0; i < kRandomQueries; ++i) {
    const Vec3 x = RandomQuery(rng, polyline.samples(), near);
    const CurvePoint global = polyline.Closest(x);
    ASSERT_TRUE(IsConsistent(curve, global, x)) << "query " << i;
    const double reference = PolylineReference(polyline, x, 0.0, kInf);
    ASSERT_NEAR(global.distance, reference, 1e-9) << "query " << i;
    ASSERT_NEAR(polyline.ClosestBruteForce(x).distance, reference, 1e-12) << "query " << i;

    const double s_hint = unit(rng);
    // Mostly short windows, sometimes one covering everything.
    const double window = polyline.Length() * (i % 10 == 0 ? 0.6 : 0.002 + 0.2 * unit(rng));
    const CurvePoint windowed = polyline.ClosestInWindow(x, s_hint, window);
    ASSERT_TRUE(IsConsistent(curve, windowed, x)) << "query " << i;
    const double windowed_reference = PolylineReference(polyline, x, s_hint, window);
    ASSERT_NEAR(windowed.distance, windowed_reference, 1e-9)
        << "query " << i << " hint " << s_hint << " window " << window;
  }
}

TEST(PolylineTest, SmoothSpiralMatchesBruteForce) {
  ExpectPolylineMatchesBruteForce(Polyline(SpiralSamples(MakeHelixA(), 3000)), 0.02);
}

TEST(PolylineTest, RandomWalkMatchesBruteForce) {
  std::mt19937 rng(kSeed + 1);
  ExpectPolylineMatchesBruteForce(Polyline(RandomWalkSamples(rng, 400)), 0.1);
}

TEST(PolylineTest, ClosedRandomWalkMatchesBruteForce) {
  std::mt19937 rng(kSeed + 2);
  ExpectPolylineMatchesBruteForce(Polyline(RandomWalkSamples(rng, 300), true), 0.1);
}

TEST(PolylineTest, FigureEightMatchesBruteForce) {
  ExpectPolylineMatchesBruteForce(Polyline(FigureEightSamples(2000), true), 0.05);
}

TEST(PolylineTest, TwoSamplesMatchBruteForce) {
  ExpectPolylineMatchesBruteForce(Polyline({Vec3(0.0, 0.0, 0.0), Vec3(1.0, 1.0, 0.0)}), 0.1);
}

// ---------------------------------------------- windowed search: continuity and the seam

TEST(PolylineTest, WindowFollowsTheBranchOfTheHintThroughTheFigureEightCrossing) {
  const Polyline polyline(FigureEightSamples(4000), true);
  const double offset = 0.02;  // m, to the left of the direction of travel.
  const double window = 0.1;   // m.
  double hint = 0.0;
  double worst_windowed_error = 0.0;  // m of arc length.
  double worst_global_error = 0.0;
  for (int step = 0; step <= 1000; ++step) {
    const double s_true = std::min(step / 1000.0, 0.9999);
    const Vec3 normal = Vec3::UnitZ().cross(polyline.Tangent(s_true));
    const Vec3 x = polyline.Position(s_true) + offset * normal;
    const CurvePoint windowed = polyline.ClosestInWindow(x, hint, window);
    hint = windowed.s;
    worst_windowed_error =
        std::max(worst_windowed_error, ParameterGap(windowed.s, s_true, true) * polyline.Length());
    worst_global_error = std::max(
        worst_global_error, ParameterGap(polyline.Closest(x).s, s_true, true) * polyline.Length());
  }
  EXPECT_LE(worst_windowed_error, 0.01);
  // Near the crossing the offset point lies on the other branch, which the global search takes.
  EXPECT_GE(worst_global_error, 1.0);
}

TEST(PolylineTest, TieAtTheCrossingGoesToTheBranchOfTheHint) {
  const Polyline polyline(FigureEightSamples(4000), true);
  const Vec3 crossing = polyline.samples()[1000];  // t = pi / 2.
  ASSERT_LE(crossing.norm(), 1e-12);
  for (const double hint : {0.25, 0.75}) {
    // A window covering everything: both branches are candidates, at the same distance.
    const CurvePoint point = polyline.ClosestInWindow(crossing, hint + 0.01, polyline.Length());
    EXPECT_NEAR(point.s, hint, 1e-6) << "hint " << hint;
  }
}

TEST(PolylineTest, WindowFollowsTheTurnOfTheHintOnASpiralAboutX) {
  // A spiral about x seen along its axis retraces one circle: every turn passes over the others.
  const double pitch = 0.01;  // m between turns.
  const Helix helix(Vec3::Zero(), Vec3::UnitX(), 0.05, pitch, 10.0);
  const Polyline polyline(SpiralSamples(helix, 3200));
  const double window = 0.05;  // m, a sixth of a turn.
  double hint = 0.05;
  double worst_windowed_error = 0.0;
  double smallest_global_error = kInf;
  for (int step = 0; step <= 800; ++step) {
    const double s_true = 0.05 + 0.8 * step / 800.0;
    // 0.6 pitch towards the next turn: nearer that turn (0.4 pitch) than its own (0.6 pitch).
    const Vec3 x = polyline.Position(s_true) + 0.6 * pitch * Vec3::UnitX();
    const CurvePoint windowed = polyline.ClosestInWindow(x, hint, window);
    hint = windowed.s;
    worst_windowed_error =
        std::max(worst_windowed_error, std::abs(windowed.s - s_true) * polyline.Length());
    smallest_global_error = std::min(smallest_global_error,
                                     std::abs(polyline.Closest(x).s - s_true) * polyline.Length());
  }
  EXPECT_LE(worst_windowed_error, 0.005);
  EXPECT_GE(smallest_global_error, 0.25);  // One turn is 0.314 m of arc.
}

TEST(HelixTest, WindowFollowsTheTurnOfTheHint) {
  const double pitch = 0.01;
  const Helix helix(Vec3::Zero(), Vec3::UnitX(), 0.05, pitch, 10.0);
  const double s_true = 0.43;
  const Vec3 x = helix.Position(s_true) + 0.6 * pitch * Vec3::UnitX();
  const CurvePoint windowed = helix.ClosestInWindow(x, s_true, 0.05);
  EXPECT_LE(std::abs(windowed.s - s_true) * helix.Length(), 0.005);
  EXPECT_GE(std::abs(helix.Closest(x).s - s_true) * helix.Length(), 0.25);
}

TEST(PolylineTest, WindowWrapsAcrossTheSeamOfAClosedPolyline) {
  std::vector<Vec3> samples;
  for (int i = 0; i < 1000; ++i) {
    const double angle = 2.0 * kPi * i / 1000.0;
    samples.emplace_back(std::cos(angle), std::sin(angle), 0.0);
  }
  const Polyline polyline(samples, true);
  const Vec3 near_start = 1.01 * polyline.Position(0.01);
  const Vec3 near_end = 1.01 * polyline.Position(0.99);
  // s 0.99 and 0.01 are 0.02 * 2 pi = 0.126 m apart across the seam.
  const CurvePoint forward = polyline.ClosestInWindow(near_start, 0.99, 0.2);
  EXPECT_NEAR(forward.s, 0.01, 1e-6);
  const CurvePoint backward = polyline.ClosestInWindow(near_end, 0.01, 0.2);
  EXPECT_NEAR(backward.s, 0.99, 1e-6);
  // A window too short to reach: the answer stays inside the window.
  const CurvePoint short_window = polyline.ClosestInWindow(near_start, 0.99, 0.05);
  const double longest_segment = 2.0 * kPi / 1000.0;
  EXPECT_LE(ParameterGap(short_window.s, 0.99, true) * polyline.Length(), 0.05 + longest_segment);
  EXPECT_GT(short_window.distance, forward.distance);
}

TEST(CurveTest, ClosedCurveParametersStayBelowOne) {
  const Circle circle(Vec3::Zero(), Vec3::UnitZ(), 1.0);
  const Polyline square(
      {Vec3(0.0, 0.0, 0.0), Vec3(1.0, 0.0, 0.0), Vec3(1.0, 1.0, 0.0), Vec3(0.0, 1.0, 0.0)}, true);
  const Vec3 just_below_seam(1.0, -1e-17, 0.0);
  EXPECT_LT(circle.Closest(just_below_seam).s, 1.0);
  const Vec3 at_start(0.0, 0.0, 0.0);
  EXPECT_LT(square.Closest(at_start).s, 1.0);
  EXPECT_LT(square.ClosestInWindow(Vec3(-1e-17, 1e-9, 0.0), 0.99, 0.1).s, 1.0);
}

// ----------------------------------------------------------------------- dispatch, inputs

TEST(CurveTest, DispatchesToTheWindowedSearchOnlyWhereItMatters) {
  const LineSegment segment(Vec3::Zero(), Vec3::UnitX());
  const Curve segment_curve = segment;
  const Vec3 x(0.9, 0.2, 0.0);
  EXPECT_EQ(segment_curve.ClosestInWindow(x, 0.0, 0.01).s, segment.Closest(x).s);

  const Polyline polyline(FigureEightSamples(400), true);
  const Curve polyline_curve = polyline;
  const Vec3 crossing_offset(0.0, 0.01, 0.0);
  EXPECT_EQ(polyline_curve.ClosestInWindow(crossing_offset, 0.75, 0.05).s,
            polyline.ClosestInWindow(crossing_offset, 0.75, 0.05).s);
  // Window <= 0 or non-finite: the global search.
  for (const double window : {0.0, -1.0, kNan, kInf}) {
    EXPECT_EQ(polyline_curve.ClosestInWindow(crossing_offset, 0.75, window).distance,
              polyline.Closest(crossing_offset).distance)
        << "window " << window;
  }
  const Helix helix = MakeHelixTight();
  const Curve helix_curve = helix;
  EXPECT_EQ(helix_curve.ClosestInWindow(x, 0.3, 0.01).s, helix.ClosestInWindow(x, 0.3, 0.01).s);
  EXPECT_DOUBLE_EQ(helix_curve.Length(), helix.Length());
  EXPECT_FALSE(helix_curve.IsClosed());
  EXPECT_TRUE(polyline_curve.IsClosed());
}

TEST(CurveTest, QueriesWithNonFiniteInputsKeepParametersInRange) {
  std::mt19937 rng(kSeed);
  const std::vector<Curve> curves = {LineSegment(Vec3::Zero(), Vec3::UnitX()),
                                     Circle(Vec3::Zero(), Vec3::UnitZ(), 1.0), MakeHelixA(),
                                     Polyline(RandomWalkSamples(rng, 30)),
                                     Polyline(RandomWalkSamples(rng, 30), true)};
  const Vec3 bad(kNan, 0.0, kInf);
  for (const Curve& curve : curves) {
    for (const CurvePoint& point : {curve.Closest(bad), curve.ClosestInWindow(bad, 0.5, 0.1),
                                    curve.ClosestInWindow(Vec3(0.1, 0.2, 0.3), kNan, 0.1),
                                    curve.ClosestInWindow(Vec3(0.1, 0.2, 0.3), 7.0, 0.1),
                                    curve.ClosestInWindow(Vec3(0.1, 0.2, 0.3), -3.0, 0.1)}) {
      EXPECT_GE(point.s, 0.0);
      EXPECT_LE(point.s, 1.0);
    }
    EXPECT_TRUE(curve.Position(kNan).allFinite());
    EXPECT_TRUE(curve.Tangent(kNan).allFinite());
  }
}

// ------------------------------------------------------------------- construction errors

TEST(LineSegmentTest, RejectsEqualEnds) {
  const std::string error =
      ConstructionError([] { LineSegment(Vec3(1.0, 2.0, 3.0), Vec3(1.0, 2.0, 3.0)); });
  EXPECT_TRUE(Contains(error,
                       "end: expected a point different from start (dT/ds != 0, eq. 1), "
                       "found [1, 2, 3]"))
      << error;
}

TEST(LineSegmentTest, RejectsNonFiniteEnds) {
  const std::string error =
      ConstructionError([] { LineSegment(Vec3(kNan, 0.0, 0.0), Vec3(0.0, kInf, 0.0)); });
  EXPECT_TRUE(Contains(error, "start: expected finite coordinates, found [nan, 0, 0]")) << error;
  EXPECT_TRUE(Contains(error, "end: expected finite coordinates, found [0, inf, 0]")) << error;
}

TEST(LineSegmentTest, RejectsInfiniteLength) {
  const std::string error =
      ConstructionError([] { LineSegment(Vec3(-1e308, 0.0, 0.0), Vec3(1e308, 0.0, 0.0)); });
  EXPECT_TRUE(Contains(error, "end: expected a finite distance from start")) << error;
  EXPECT_TRUE(Contains(error, "found inf")) << error;
}

TEST(CircleTest, RejectsNonPositiveRadius) {
  EXPECT_TRUE(Contains(ConstructionError([] { Circle(Vec3::Zero(), Vec3::UnitZ(), 0.0); }),
                       "radius: expected > 0, found 0"));
  EXPECT_TRUE(Contains(ConstructionError([] { Circle(Vec3::Zero(), Vec3::UnitZ(), -0.5); }),
                       "radius: expected > 0, found -0.5"));
  EXPECT_TRUE(Contains(ConstructionError([] { Circle(Vec3::Zero(), Vec3::UnitZ(), kNan); }),
                       "radius: expected a finite value, found nan"));
  EXPECT_TRUE(Contains(ConstructionError([] { Circle(Vec3::Zero(), Vec3::UnitZ(), kInf); }),
                       "radius: expected a finite value, found inf"));
}

TEST(CircleTest, RejectsZeroOrNonFiniteNormal) {
  EXPECT_TRUE(Contains(ConstructionError([] { Circle(Vec3::Zero(), Vec3::Zero(), 1.0); }),
                       "normal: expected a finite non-zero direction vector, found [0, 0, 0]"));
  EXPECT_TRUE(Contains(ConstructionError([] { Circle(Vec3::Zero(), Vec3(0.0, kNan, 1.0), 1.0); }),
                       "normal: expected a finite non-zero direction vector, found [0, nan, 1]"));
}

TEST(CircleTest, RejectsNonFiniteCentreAndReference) {
  EXPECT_TRUE(Contains(ConstructionError([] { Circle(Vec3(kInf, 0.0, 0.0), Vec3::UnitZ(), 1.0); }),
                       "centre: expected finite coordinates, found [inf, 0, 0]"));
  EXPECT_TRUE(Contains(
      ConstructionError([] { Circle(Vec3::Zero(), Vec3::UnitZ(), 1.0, Vec3(0.0, 0.0, kNan)); }),
      "reference: expected finite coordinates, found [0, 0, nan]"));
}

TEST(CircleTest, ReportsEveryProblemAtOnce) {
  const std::string error = ConstructionError([] { Circle(Vec3::Zero(), Vec3::Zero(), 0.0); });
  EXPECT_TRUE(Contains(error, "normal: expected")) << error;
  EXPECT_TRUE(Contains(error, "radius: expected > 0, found 0")) << error;
}

TEST(HelixTest, RejectsZeroOrNonFinitePitch) {
  const std::string zero =
      ConstructionError([] { Helix(Vec3::Zero(), Vec3::UnitZ(), 1.0, 0.0, 2.0); });
  EXPECT_TRUE(Contains(zero, "pitch: expected != 0")) << zero;
  EXPECT_TRUE(Contains(zero, "use Circle")) << zero;
  EXPECT_TRUE(Contains(zero, "found 0")) << zero;
  EXPECT_TRUE(
      Contains(ConstructionError([] { Helix(Vec3::Zero(), Vec3::UnitZ(), 1.0, kNan, 2.0); }),
               "pitch: expected a finite value, found nan"));
}

TEST(HelixTest, RejectsNonPositiveTurnsAndRadius) {
  EXPECT_TRUE(Contains(ConstructionError([] { Helix(Vec3::Zero(), Vec3::UnitZ(), 1.0, 0.1, 0.0); }),
                       "turns: expected > 0, found 0"));
  EXPECT_TRUE(
      Contains(ConstructionError([] { Helix(Vec3::Zero(), Vec3::UnitZ(), 1.0, 0.1, -2.0); }),
               "turns: expected > 0, found -2"));
  EXPECT_TRUE(
      Contains(ConstructionError([] { Helix(Vec3::Zero(), Vec3::UnitZ(), 1.0, 0.1, kInf); }),
               "turns: expected a finite value, found inf"));
  EXPECT_TRUE(Contains(ConstructionError([] { Helix(Vec3::Zero(), Vec3::UnitZ(), 0.0, 0.1, 1.0); }),
                       "radius: expected > 0, found 0"));
}

TEST(HelixTest, RejectsZeroAxisAndNonFinitePoints) {
  EXPECT_TRUE(Contains(ConstructionError([] { Helix(Vec3::Zero(), Vec3::Zero(), 1.0, 0.1, 1.0); }),
                       "axis: expected a finite non-zero direction vector, found [0, 0, 0]"));
  EXPECT_TRUE(
      Contains(ConstructionError([] { Helix(Vec3(0.0, kNan, 0.0), Vec3::UnitZ(), 1.0, 0.1, 1.0); }),
               "base: expected finite coordinates, found [0, nan, 0]"));
  EXPECT_TRUE(Contains(ConstructionError([] {
                         Helix(Vec3::Zero(), Vec3::UnitZ(), 1.0, 0.1, 1.0, Vec3(kInf, 0, 0));
                       }),
                       "reference: expected finite coordinates, found [inf, 0, 0]"));
}

TEST(HelixTest, RejectsInfiniteLength) {
  const std::string error =
      ConstructionError([] { Helix(Vec3::Zero(), Vec3::UnitZ(), 1.0, 1e300, 1e300); });
  EXPECT_TRUE(Contains(error, "turns: expected a helix of finite length")) << error;
  EXPECT_TRUE(Contains(error, "found inf")) << error;
}

TEST(PolylineTest, RejectsRepeatedConsecutiveSample) {
  const std::string error = ConstructionError([] {
    Polyline({Vec3(0.0, 0.0, 0.0), Vec3(1.0, 0.0, 0.0), Vec3(1.0, 2.0, 3.0), Vec3(1.0, 2.0, 3.0)});
  });
  EXPECT_TRUE(Contains(error,
                       "samples[3]: expected a point different from samples[2] (dT/ds != 0, eq. "
                       "1), found [1, 2, 3]"))
      << error;
}

TEST(PolylineTest, RejectsTooFewSamples) {
  EXPECT_TRUE(Contains(ConstructionError([] { Polyline({Vec3(1.0, 2.0, 3.0)}); }),
                       "samples: expected at least 2 distinct points, found 1"));
  EXPECT_TRUE(Contains(ConstructionError([] { Polyline(std::vector<Vec3>{}); }),
                       "samples: expected at least 2 distinct points, found 0"));
}

TEST(PolylineTest, RejectsClosedPolylineWithFewerThanThreeSamples) {
  const std::string two = ConstructionError([] {
    Polyline({Vec3(0.0, 0.0, 0.0), Vec3(1.0, 0.0, 0.0)}, true);
  });
  EXPECT_TRUE(Contains(two, "samples: expected at least 3 distinct points for a closed polyline"))
      << two;
  EXPECT_TRUE(Contains(two, "found 2")) << two;
  // Three given, but the last repeats the first and is dropped.
  const std::string repeated = ConstructionError([] {
    Polyline({Vec3(0.0, 0.0, 0.0), Vec3(1.0, 0.0, 0.0), Vec3(0.0, 0.0, 0.0)}, true);
  });
  EXPECT_TRUE(Contains(repeated, "samples: expected at least 3")) << repeated;
  EXPECT_TRUE(Contains(repeated, "found 2")) << repeated;
}

TEST(PolylineTest, RejectsNonFiniteSamples) {
  const std::string error = ConstructionError([] {
    Polyline({Vec3(0.0, 0.0, 0.0), Vec3(kNan, 0.0, 0.0), Vec3(1.0, kInf, 0.0)});
  });
  EXPECT_TRUE(Contains(error, "samples[1]: expected finite coordinates, found [nan, 0, 0]"))
      << error;
  EXPECT_TRUE(Contains(error, "samples[2]: expected finite coordinates, found [1, inf, 0]"))
      << error;
}

TEST(PolylineTest, RejectsInfiniteLength) {
  const std::string error = ConstructionError([] {
    Polyline({Vec3(-1e308, 0.0, 0.0), Vec3(1e308, 0.0, 0.0), Vec3(1e308, 1e308, 0.0)});
  });
  EXPECT_TRUE(Contains(error, "samples: expected a finite total length in metres, found inf"))
      << error;
}

// ------------------------------------------------------------------------- no allocation

TEST(CurveTest, QueriesDoNotAllocate) {
  std::mt19937 rng(kSeed);
  const std::vector<Curve> curves = {
      LineSegment(Vec3::Zero(), Vec3(1.0, 1.0, 0.0)),
      Circle(Vec3::Zero(), Vec3::UnitZ(), 0.5),
      MakeHelixTight(),
      Polyline(SpiralSamples(MakeHelixA(), 5000)),
      Polyline(FigureEightSamples(3000), true),
  };
  std::vector<Vec3> queries;
  for (int i = 0; i < 10000; ++i) {
    queries.push_back(RandomPoint(rng, Vec3::Constant(-1.0), Vec3::Constant(1.0)));
  }
  // The counter counts: one vector allocates once.
  const std::size_t before_check = g_allocation_count.load();
  {
    std::vector<int> probe(16, 1);
    volatile int sink = probe[3];
    (void)sink;
  }
  ASSERT_EQ(g_allocation_count.load() - before_check, 1u);

  double checksum = 0.0;
  const std::size_t before = g_allocation_count.load();
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const Curve& curve = curves[i % curves.size()];
    const CurvePoint global = curve.Closest(queries[i]);
    const CurvePoint windowed = curve.ClosestInWindow(queries[i], global.s, 0.05);
    checksum +=
        global.distance + windowed.s + curve.Position(windowed.s).x() + curve.Tangent(global.s).y();
    if (const auto* polyline = std::get_if<Polyline>(&curve.variant())) {
      checksum += polyline->ClosestBruteForce(queries[i]).distance;
    }
  }
  const std::size_t allocations = g_allocation_count.load() - before;
  EXPECT_EQ(allocations, 0u);
  EXPECT_TRUE(std::isfinite(checksum));
}

}  // namespace
}  // namespace teleop::core

#include <teleop/core/speed_profile.hpp>

#include <teleop/core/constants.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace teleop::core {
namespace {

using teleop::core::kPi;

TEST(SpeedProfile, CosineIsThePapersCircleProfile) {
  // Section VI.B: v(theta) = 0.21 + 0.2 cos(theta), theta = 2 pi s on a circle.
  const SpeedProfile profile = CosineSpeed{0.21, 0.2};
  for (double s : {0.0, 0.1, 0.25, 0.5, 0.9}) {
    EXPECT_NEAR(profile.At(s, Vec3::Zero()), 0.21 + 0.2 * std::cos(2 * kPi * s), 1e-15);
  }
  EXPECT_NEAR(profile.Minimum(), 0.01, 1e-15);
  EXPECT_DOUBLE_EQ(profile.Maximum(), 0.41);
}

TEST(SpeedProfile, SampledInterpolatesLinearlyAndHoldsEnds) {
  const SpeedProfile profile = SampledSpeed{{0.0, 0.5, 1.0}, {0.1, 0.3, 0.0}};
  EXPECT_DOUBLE_EQ(profile.At(0.25, Vec3::Zero()), 0.2);
  EXPECT_DOUBLE_EQ(profile.At(0.75, Vec3::Zero()), 0.15);
  EXPECT_DOUBLE_EQ(profile.At(-1.0, Vec3::Zero()), 0.1);
  EXPECT_DOUBLE_EQ(profile.At(2.0, Vec3::Zero()), 0.0);
}

TEST(SpeedProfile, AxisCosineDependsOnPositionAlongTheAxis) {
  AxisCosineSpeed axis;
  axis.origin = Vec3(1, 0, 0);
  axis.axis = Vec3(2, 0, 0);  // Normalised at construction.
  axis.x_start = 0.0;
  axis.x_end = 0.2;
  axis.mean = 0.1;
  axis.amplitude = 0.05;
  const SpeedProfile profile = axis;
  EXPECT_NEAR(profile.At(0.0, Vec3(1.0, 5, 5)), 0.15, 1e-15);  // u = 0
  EXPECT_NEAR(profile.At(0.0, Vec3(1.1, 0, 0)), 0.05, 1e-15);  // u = 0.5
  EXPECT_NEAR(profile.At(0.0, Vec3(3.0, 0, 0)), 0.15, 1e-15);  // clamped at u = 1
}

void ExpectRejected(const SpeedProfile::Variant& v, const std::string& key,
                    const std::string& found) {
  try {
    std::visit([](const auto& p) { SpeedProfile profile(p); }, v);
    FAIL() << "accepted a profile with a bad " << key;
  } catch (const ParameterError& error) {
    const std::string text = error.what();
    EXPECT_NE(text.find(key), std::string::npos) << text;
    EXPECT_NE(text.find("found " + found), std::string::npos) << text;
  }
}

TEST(SpeedProfile, RejectsProfilesThatGoNegativeOrAreMalformed) {
  ExpectRejected(ConstantSpeed{-0.1}, "speed", "-0.1");
  ExpectRejected(CosineSpeed{0.1, 0.2}, "mean", "0.1");
  ExpectRejected(CosineSpeed{NAN, 0.0}, "mean", "nan");
  ExpectRejected(SampledSpeed{{0.0, 0.5}, {0.1, -0.2}}, "speed[1]", "-0.2");
  ExpectRejected(SampledSpeed{{0.0, 0.5, 0.4}, {0.1, 0.1, 0.1}}, "s[2]", "0.4");
  ExpectRejected(SampledSpeed{{0.0, 0.5}, {0.1}}, "speed", "1 values");
  ExpectRejected(SampledSpeed{{}, {}}, "s", "none");
  AxisCosineSpeed flat;
  flat.x_end = flat.x_start;
  ExpectRejected(flat, "x_end", "0");
  AxisCosineSpeed no_axis;
  no_axis.axis = Vec3::Zero();
  ExpectRejected(no_axis, "axis", "[0, 0, 0]");
}

}  // namespace
}  // namespace teleop::core

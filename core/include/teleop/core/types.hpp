#pragma once
// Common types of the pure core. SI units everywhere: metres, seconds, newtons, kilograms.

#include <Eigen/Core>

#include <stdexcept>
#include <string>
#include <vector>

namespace teleop::core {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// Thrown at set-up (never inside a control step) when parameters are invalid. what() lists every
/// problem found, one per line, each naming the key, the expected value and the value found.
class ParameterError : public std::invalid_argument {
 public:
  explicit ParameterError(const std::vector<std::string>& problems);
  const std::vector<std::string>& problems() const noexcept { return problems_; }

 private:
  std::vector<std::string> problems_;
};

/// Collects validation problems so one validation reports all of them at once.
class ProblemList {
 public:
  /// Records "key: expected <expected>, found <found>" unless `ok`.
  void Require(bool ok, const std::string& key, const std::string& expected, double found);
  void Require(bool ok, const std::string& key, const std::string& expected,
               const std::string& found);
  /// Prefixes every problem of `other` with `prefix` + "." and appends them.
  void Append(const std::string& prefix, const ProblemList& other);
  bool empty() const noexcept { return problems_.empty(); }
  const std::vector<std::string>& problems() const noexcept { return problems_; }
  /// Throws ParameterError when any problem was recorded.
  void ThrowIfAny() const;

 private:
  std::vector<std::string> problems_;
};

/// Formats a number for error messages (shortest round-trip form; "nan", "inf" as such).
std::string FormatNumber(double value);
/// Formats a vector as "[x, y, z]".
std::string FormatVector(const Vec3& v);

}  // namespace teleop::core

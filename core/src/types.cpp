#include <teleop/core/types.hpp>

#include <charconv>
#include <cmath>

namespace teleop::core {
namespace {
std::string JoinLines(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) {
    if (!text.empty()) text += '\n';
    text += line;
  }
  return text;
}
}  // namespace

ParameterError::ParameterError(const std::vector<std::string>& problems)
    : std::invalid_argument(JoinLines(problems)), problems_(problems) {}

void ProblemList::Require(bool ok, const std::string& key, const std::string& expected,
                          double found) {
  Require(ok, key, expected, FormatNumber(found));
}

void ProblemList::Require(bool ok, const std::string& key, const std::string& expected,
                          const std::string& found) {
  if (!ok) problems_.push_back(key + ": expected " + expected + ", found " + found);
}

void ProblemList::Append(const std::string& prefix, const ProblemList& other) {
  for (const auto& problem : other.problems_) problems_.push_back(prefix + "." + problem);
}

void ProblemList::ThrowIfAny() const {
  if (!problems_.empty()) throw ParameterError(problems_);
}

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  // Shortest representation that round-trips; plain notation where it is the shorter.
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string FormatVector(const Vec3& v) {
  return "[" + FormatNumber(v.x()) + ", " + FormatNumber(v.y()) + ", " + FormatNumber(v.z()) + "]";
}

}  // namespace teleop::core

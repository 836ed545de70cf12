#pragma once
// Checks of the numeric command-line options of every `teleop` subcommand. CLI11's Range and
// NonNegativeNumber let NaN through (every comparison with NaN is false: `--duration nan` never
// ended), so every floating-point option uses Finite(): a finite number in a range. CLI11 puts
// the option's name before the message ("--duration: expected a finite number in [0, 1e+06] s,
// found nan"); the program exits with CLI11's validation code.

#include <CLI/CLI.hpp>

#include <cmath>
#include <sstream>
#include <string>

namespace teleop::tools {

/// Longest duration an option accepts, s (11.6 days; 0 usually means "until Ctrl-C").
constexpr double kMaxDurationS = 1e6;

/// A finite number in [min, max] (`min_open`: in (min, max]), `unit` for the message.
inline CLI::Validator Finite(double min, double max, const std::string& unit,
                             bool min_open = false) {
  std::ostringstream range;
  range << (min_open ? "(" : "[") << min << ", " << max << "]" << (unit.empty() ? "" : " ") << unit;
  const std::string expected = range.str();
  return CLI::Validator(
      [min, max, min_open, expected](std::string& input) -> std::string {
        double value = 0.0;
        const bool number = CLI::detail::lexical_cast(input, value);
        const bool in_range = number && std::isfinite(value) &&
                              (min_open ? value > min : value >= min) && value <= max;
        return in_range ? std::string()
                        : "expected a finite number in " + expected + ", found " + input;
      },
      "FINITE in " + expected);
}

/// A duration in s: [0, kMaxDurationS] (0: no limit), or (0, kMaxDurationS] with `positive`.
inline CLI::Validator Duration(bool positive = false) {
  return Finite(0.0, kMaxDurationS, "s", positive);
}

}  // namespace teleop::tools

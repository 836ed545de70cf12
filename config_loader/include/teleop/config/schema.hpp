#pragma once
// One schema per parameter struct, as ros2_controllers' generate_parameter_library declares a
// parameter once: a table per configuration section of (key, member, unit, bounds, description).
// The YAML reader, the range validation and docs/configuration.md (`teleop config-docs`) are all
// driven by these tables (config_loader/src/sections.hpp). The default of a key is its struct's
// member initialiser, read from a default-constructed configuration, so it is written once too.
//
// Physical ranges (issue 11), one rule per kind of key, applied by the tables:
//   rates (`*_hz`)                       [1, 10000] Hz (1 Hz .. 10 kHz);
//   times in ms (`*_ms`)                 [0, 60000] ms (up to 60 s; a timeout > 0);
//   other frequencies (cut-offs, bands)  up to 10000 Hz;
//   durations and scripted times, s      up to 86400 s (one day);
//   other times in s (ramps, delays)     up to 60 s.
// Where a core struct's Validate() checks a bound too, its message is the one reported and the
// schema's bound never admits a value the core refuses (tests/config/config_test.cpp checks it).

#include <teleop/core/fixtures.hpp>
#include <teleop/core/trajectory_spec.hpp>
#include <teleop/core/types.hpp>

#include <array>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace teleop::config::schema {

constexpr double kMinRateHz = 1.0;      ///< Lowest loop rate, Hz.
constexpr double kMaxRateHz = 10000.0;  ///< Highest loop rate, Hz (a faster loop is a busy loop).
constexpr double kMaxTimeMs = 60000.0;  ///< Longest time given in ms (watchdogs, timeouts), ms.
constexpr double kMaxFrequencyHz = 10000.0;  ///< Highest filter frequency, Hz.
constexpr double kMaxDurationS = 86400.0;    ///< Longest run or scripted time, s.
constexpr double kMaxDelayS = 60.0;          ///< Longest ramp, delay or time constant, s.

/// An interval of accepted numbers; every bound is optional, values must also be finite.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;  ///< min itself excluded.
  bool max_open = false;  ///< max itself excluded.
  bool Contains(double value) const;
  /// "in [1, 10000]", "> 0", ">= 0", "<= 5" or "" (any finite value).
  std::string Text() const;
};
inline Range AnyFinite() { return Range{}; }
inline Range AtLeast(double min) { return Range{min, std::numeric_limits<double>::infinity()}; }
inline Range Above(double min) {
  return Range{min, std::numeric_limits<double>::infinity(), true, false};
}
inline Range Closed(double min, double max) { return Range{min, max}; }
/// (min, max].
inline Range LeftOpen(double min, double max) { return Range{min, max, true, false}; }

using Clutch = std::vector<std::array<double, 2>>;

/// The member a key sets, by type.
template <class S>
using Member =
    std::variant<double S::*, int S::*, bool S::*, std::string S::*, core::Vec3 S::*,
                 std::vector<double> S::*, std::vector<core::Vec3> S::*, core::FixtureKind S::*,
                 Clutch S::*, core::CurveKind S::*, core::SpeedKind S::*>;

/// One key of a section.
template <class S>
struct Field {
  Field(const char* key_, Member<S> member_, const char* unit_, Range range_,
        const char* description_, std::vector<std::string> choices_ = {}, bool broadcast_ = false)
      : key(key_),
        member(member_),
        unit(unit_),
        range(range_),
        description(description_),
        choices(std::move(choices_)),
        broadcast(broadcast_) {}
  const char* key;
  Member<S> member;
  const char* unit;         ///< SI unit of the value ("" when dimensionless or not a number).
  Range range;              ///< Numbers; for a point or a list, each coordinate.
  const char* description;  ///< One line, with the paper's symbol and equation where there is one.
  std::vector<std::string> choices;  ///< Strings: the accepted values (empty: any).
  bool broadcast;                    ///< [x, y, z]: a single number sets every axis.
};

/// The keys of one section (one struct).
template <class S>
using Table = std::vector<Field<S>>;

/// One key as documented: what docs/configuration.md shows and the tests check.
struct FieldInfo {
  std::string section;  ///< "engine.coupling", "slaves[]", "" for the top level.
  std::string key;      ///< "stiffness".
  std::string type;     ///< "number", "integer", "true/false", "string", "[x, y, z]", ...
  std::string unit;
  bool numeric = false;  ///< number or integer: `range` applies.
  Range range;
  std::string choices;       ///< "line, circle, ..." or "".
  std::string default_text;  ///< Of a default-constructed configuration.
  std::string description;
  /// For a number of a struct the core validates: whether the core's Validate() accepts `value`
  /// set into a default struct (no problem named after the key). Empty for other keys.
  std::function<bool(double)> core_accepts;
};

/// Every key of the configuration, section by section in file order.
std::vector<FieldInfo> Fields();

/// docs/configuration.md, generated from the tables (`teleop config-docs` prints it).
std::string ConfigurationMarkdown();

}  // namespace teleop::config::schema

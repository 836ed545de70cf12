#include <teleop/config/schema.hpp>

#include "sections.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <type_traits>
#include <utility>

namespace teleop::config::schema {

bool Range::Contains(double value) const {
  if (!std::isfinite(value)) return false;
  if (min_open ? !(value > min) : !(value >= min)) return false;
  if (max_open ? !(value < max) : !(value <= max)) return false;
  return true;
}

std::string Range::Text() const {
  const bool has_min = std::isfinite(min);
  const bool has_max = std::isfinite(max);
  if (has_min && has_max) {
    return std::string("in ") + (min_open ? "(" : "[") + core::FormatNumber(min) + ", " +
           core::FormatNumber(max) + (max_open ? ")" : "]");
  }
  if (has_min) return std::string(min_open ? "> " : ">= ") + core::FormatNumber(min);
  if (has_max) return std::string(max_open ? "< " : "<= ") + core::FormatNumber(max);
  return "";
}

namespace {

using core::Vec3;

// The core's verdict on a struct, for the structs that have one.
template <class S, class = void>
struct HasValidate : std::false_type {};
template <class S>
struct HasValidate<S, std::enable_if_t<std::is_same_v<decltype(std::declval<const S&>().Validate()),
                                                      core::ProblemList>>> : std::true_type {};
template <class S, class = void>
struct HasProblems : std::false_type {};
template <class S>
struct HasProblems<S, std::void_t<decltype(std::declval<const S&>().Problems())>> : std::true_type {
};

template <class S>
constexpr bool kCoreValidated = HasValidate<S>::value || HasProblems<S>::value;

template <class S>
core::ProblemList CoreProblems(const S& s) {
  if constexpr (HasValidate<S>::value) {
    return s.Validate();
  } else {
    return s.Problems();
  }
}
core::ProblemList CoreProblems(const DdsConfig& d) { return dds::Validate(d); }
template <>
constexpr bool kCoreValidated<DdsConfig> = true;
// A curve's or a speed's rules join its members (a helix's pitch != 0, mean >= |amplitude|) and
// depend on its kind: one member probed against the defaults says nothing about them.
template <>
constexpr bool kCoreValidated<core::CurveSpec> = false;
template <>
constexpr bool kCoreValidated<core::SpeedSpec> = false;

// The struct a probe changes one member of: the defaults, with the partners of a bound that
// depends on another member set to the most permissive value the configuration allows.
template <class S>
S ProbeBase() {
  return S{};
}
template <>
core::TremorFilterParams ProbeBase<core::TremorFilterParams>() {
  core::TremorFilterParams t;
  t.sample_rate = kMaxRateHz;  // The fastest slave.rate_hz allowed.
  return t;
}
template <>
core::DemonstrationParams ProbeBase<core::DemonstrationParams>() {
  core::DemonstrationParams d;
  d.pause_speed_fraction = std::numeric_limits<double>::denorm_min();  // resume >= pause.
  return d;
}

std::string Text(double v) { return core::FormatNumber(v); }
std::string Text(int v) { return std::to_string(v); }
std::string Text(bool v) { return v ? "true" : "false"; }
std::string Text(const std::string& v) { return "'" + v + "'"; }
std::string Text(const Vec3& v) { return core::FormatVector(v); }
std::string Text(core::FixtureKind v) { return std::string(core::ToString(v)); }
std::string Text(core::CurveKind v) { return std::string(core::ToString(v)); }
std::string Text(core::SpeedKind v) { return std::string(core::ToString(v)); }
std::string Text(const std::vector<double>& v) {
  std::string text = "[";
  for (std::size_t i = 0; i < v.size(); ++i) text += (i ? ", " : "") + core::FormatNumber(v[i]);
  return text + "]";
}
std::string Text(const std::vector<Vec3>& v) {
  std::string text = "[";
  for (std::size_t i = 0; i < v.size(); ++i) text += (i ? ", " : "") + core::FormatVector(v[i]);
  return text + "]";
}
std::string Text(const Clutch& v) {
  std::string text = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    text +=
        (i ? ", [" : "[") + core::FormatNumber(v[i][0]) + ", " + core::FormatNumber(v[i][1]) + "]";
  }
  return text + "]";
}

const char* TypeName(double) { return "number"; }
const char* TypeName(int) { return "integer"; }
const char* TypeName(bool) { return "true/false"; }
const char* TypeName(const std::string&) { return "string"; }
const char* TypeName(const Vec3&) { return "[x, y, z]"; }
const char* TypeName(core::FixtureKind) { return "string"; }
const char* TypeName(core::CurveKind) { return "string"; }
const char* TypeName(core::SpeedKind) { return "string"; }
const char* TypeName(const std::vector<double>&) { return "list of numbers"; }
const char* TypeName(const std::vector<Vec3>&) { return "list of [x, y, z]"; }
const char* TypeName(const Clutch&) { return "list of [press, release]"; }

class Collector {
 public:
  Collector(std::string prefix, std::vector<FieldInfo>& out)
      : prefix_(std::move(prefix)), out_(out) {}

  template <class S>
  void operator()(const std::string& path, const Table<S>& table, const S& defaults) {
    std::string section = prefix_;
    if (!path.empty()) section += (section.empty() ? "" : ".") + path;
    for (const auto& f : table) {
      FieldInfo info;
      info.section = section;
      info.key = f.key;
      info.unit = f.unit;
      info.range = f.range;
      info.description = f.description;
      for (std::size_t i = 0; i < f.choices.size(); ++i) {
        info.choices += (i ? ", " : "") + f.choices[i];
      }
      std::visit(
          [&](auto member) {
            using T = std::decay_t<decltype(defaults.*member)>;
            info.type = TypeName(defaults.*member);
            info.default_text = Text(defaults.*member);
            constexpr bool kNumber = std::is_same_v<T, double> || std::is_same_v<T, int>;
            info.numeric = kNumber;
            if constexpr (kNumber && kCoreValidated<S>) {
              const std::string key = f.key;
              info.core_accepts = [member, key](double value) {
                S probe = ProbeBase<S>();
                probe.*member = static_cast<T>(value);
                const core::ProblemList problems = CoreProblems(probe);
                for (const auto& p : problems.problems()) {
                  if (p.compare(0, key.size() + 1, key + ":") == 0) return false;
                }
                return true;
              };
            }
          },
          f.member);
      out_.push_back(std::move(info));
    }
  }

 private:
  std::string prefix_;
  std::vector<FieldInfo>& out_;
};

std::string Cell(std::string text) {
  std::string escaped;
  for (char c : text) {
    if (c == '|')
      escaped += "\\|";
    else
      escaped += c;
  }
  return escaped;
}

}  // namespace

std::vector<FieldInfo> Fields() {
  std::vector<FieldInfo> fields;
  const TeleopConfig defaults;
  Collector collect("", fields);
  sections::VisitSections(defaults, collect);
  const SlaveConfig slave;
  Collector collect_slave("slaves[]", fields);
  sections::VisitSlave(slave, collect_slave);
  return fields;
}

std::string ConfigurationMarkdown() {
  std::ostringstream md;
  md << "# Configuration\n\n"
     << "<!-- Generated by `teleop config-docs` from the tables of config_loader/src/sections.hpp;"
        " do not edit (tests/config/config_test.cpp fails when this file is out of date). -->\n\n"
     << "One YAML file configures a whole setup (config/*.yaml): every node and the launcher "
        "read it. A missing key keeps its default; an unknown key, a key given twice, a value "
        "out of its range and an empty file are errors naming the key (and the line), what "
        "was expected and what was found. Every rule a node applies when it starts is checked "
        "when the file is loaded.\n\n"
     << "Units are SI; a key in another unit says so in its name (`watchdog_ms`, `rate_hz`). "
        "Physical ranges: every rate (`*_hz`) in ["
     << kMinRateHz << ", " << kMaxRateHz << "] Hz; every time in ms (`*_ms`) up to " << kMaxTimeMs
     << " ms; other frequencies up "
        "to "
     << kMaxFrequencyHz << " Hz; durations and scripted times up to " << kMaxDurationS
     << " s; other times (ramps, delays, time constants) up to " << kMaxDelayS << " s.\n\n"
     << "Rules across sections:\n\n"
     << "- `slaves[].tremor.lowpass_cutoff` and `notch_frequency` below 0.45 `slave.rate_hz` "
        "(the filter samples at that rate);\n"
     << "- `master.watchdog_ms`, `proxy.master_timeout_ms` and `slave.proxy_timeout_ms` longer "
        "than one period of `master.rate_hz`; `proxy.slave_timeout_ms` longer than one period "
        "of `slave.rate_hz`;\n"
     << "- `engine.max_step` at least one period of `master.rate_hz` and of `sim.rate_hz`;\n"
     << "- `slaves[].id` unique, at most 16 entries; `dds.namespace` as the participant "
        "requires;\n"
     << "- `link.domain` other than `dds.domain` when `link.enabled`; with `loss_model: "
        "gilbert_elliott`, `loss` at most `burst_length / (1 + burst_length)` (docs/link.md);\n"
     << "- `ros2_mirror.frame_id` a tf2 frame name (docs/ros2.md).\n\n"
     << "Renamed keys: `engine.admittance.speed_gain` is read as `engine.admittance.k_p` (giving "
        "both is an error). A `trajectory.curve` of type `recording` takes its speed from the "
        "recording (`trajectory.speed` absent or of type `recording`).\n";
  std::string section = "\x01";
  for (const FieldInfo& f : Fields()) {
    if (f.section != section) {
      section = f.section;
      md << "\n## `" << (section.empty() ? std::string("(top level)") : section) << "`\n\n"
         << "| key | type | unit | range | default | description |\n"
         << "|---|---|---|---|---|---|\n";
    }
    std::string range =
        f.choices.empty() ? (f.numeric ? f.range.Text() : "") : "one of " + f.choices;
    if (range.empty() && f.numeric) range = "finite";
    md << "| `" << f.key << "` | " << f.type << " | " << Cell(f.unit) << " | " << Cell(range)
       << " | " << Cell(f.default_text) << " | " << Cell(f.description) << " |\n";
  }
  return md.str();
}

}  // namespace teleop::config::schema

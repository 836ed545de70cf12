#include <teleop/config/config.hpp>

#include <teleop/recording/recording.hpp>

#include <yaml-cpp/yaml.h>

#include "sections.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <variant>

namespace teleop::config {
namespace {

using core::Vec3;

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list of " + std::to_string(node.size());
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "nothing";
  }
}

std::string ScalarOr(const YAML::Node& node) {
  return node.IsScalar() ? node.Scalar() : Describe(node);
}

// ---- reading one value: false when the YAML value has the wrong type ---------------------------

bool ReadVec3(const YAML::Node& value, Vec3& out) {
  if (!value.IsSequence() || value.size() != 3) return false;
  try {
    for (int i = 0; i < 3; ++i) out[i] = value[i].as<double>();
  } catch (const YAML::Exception&) {
    return false;
  }
  return true;
}

template <class S>
using Field = schema::Field<S>;

/// Reads `value` into `out` or records "key: expected <type>, found <value>".
class ValueReader {
 public:
  ValueReader(std::vector<std::string>& problems) : problems_(problems) {}

  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>& f, double& out) {
    try {
      if (!value.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<double>();
    } catch (const YAML::Exception&) {
      Bad(key, "a number", value);
    }
    (void)f;
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&, int& out) {
    try {
      if (!value.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<int>();
    } catch (const YAML::Exception&) {
      Bad(key, "an integer", value);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&, bool& out) {
    try {
      if (!value.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<bool>();
    } catch (const YAML::Exception&) {
      Bad(key, "true or false", value);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&, std::string& out) {
    if (!value.IsScalar()) return Bad(key, "a string", value);
    out = value.Scalar();
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>& f, Vec3& out) {
    if (f.broadcast && value.IsScalar()) {
      try {
        out = Vec3::Constant(value.as<double>());
      } catch (const YAML::Exception&) {
        Bad(key, "a number or a list of 3 numbers [x, y, z]", value);
      }
      return;
    }
    if (!ReadVec3(value, out)) Bad(key, "a list of 3 numbers [x, y, z]", value);
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&,
            std::vector<double>& out) {
    try {
      if (!value.IsSequence()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<std::vector<double>>();
    } catch (const YAML::Exception&) {
      Bad(key, "a list of numbers", value);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&,
            std::vector<Vec3>& out) {
    if (!value.IsSequence()) return Bad(key, "a list of points [x, y, z]", value);
    out.clear();
    for (std::size_t i = 0; i < value.size(); ++i) {
      Vec3 point;
      if (!ReadVec3(value[i], point)) {
        Bad(key + "[" + std::to_string(i) + "]", "a list of 3 numbers [x, y, z]", value[i]);
        continue;
      }
      out.push_back(point);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>& f,
            core::FixtureKind& out) {
    if (!value.IsScalar() || !core::ParseFixtureKind(value.Scalar(), out)) {
      Bad(key, sections::OneOf(f.choices), value);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&,
            schema::Clutch& out) {
    if (!value.IsSequence()) {
      return Bad(key, "a list of [press, release] pairs in s", value);
    }
    out.clear();
    for (std::size_t i = 0; i < value.size(); ++i) {
      try {
        const std::vector<double> pair = value[i].as<std::vector<double>>();
        if (pair.size() != 2) throw YAML::Exception(YAML::Mark(), "");
        out.push_back({pair[0], pair[1]});
      } catch (const YAML::Exception&) {
        Bad(key + "[" + std::to_string(i) + "]", "[press, release] in s", value[i]);
      }
    }
  }

 private:
  void Bad(const std::string& key, const std::string& expected, const YAML::Node& value) {
    problems_.push_back(key + ": expected " + expected + ", found " + Describe(value));
  }
  std::vector<std::string>& problems_;
};

// ---- reading a tree of sections ---------------------------------------------------------------

/// Reads the sections of one YAML mapping (the document, or one `slaves` entry) by their dotted
/// paths, remembers which keys each mapping may hold, and reports the others as unknown.
class TreeReader {
 public:
  TreeReader(YAML::Node root, std::string prefix, std::vector<std::string>& problems)
      : root_(std::move(root)), prefix_(std::move(prefix)), problems_(problems),
        values_(problems) {}

  /// Reads every key of `table` present in the mapping at `path` into `out`.
  template <class S>
  void operator()(const std::string& path, const schema::Table<S>& table, S& out) {
    YAML::Node node;
    const bool present = MapAt(path, node);
    for (const auto& f : table) {
      known_[path].insert(f.key);
      if (!present) continue;
      const YAML::Node& map = node;
      const YAML::Node value = map[f.key];  // const lookup: never inserts the key.
      if (!value.IsDefined()) continue;
      std::visit([&](auto member) { values_.Read(value, Key(path, f.key), f, out.*member); },
                 f.member);
    }
  }

  /// Reads `old_key` of the mapping at `path` as `new_key` of `table` (a renamed key).
  template <class S>
  void Alias(const std::string& path, const std::string& old_key, const std::string& new_key,
             const schema::Table<S>& table, S& out) {
    known_[path].insert(old_key);
    YAML::Node node;
    if (!MapAt(path, node)) return;
    const YAML::Node& map = node;
    const YAML::Node value = map[old_key];
    if (!value.IsDefined()) return;
    if (map[new_key].IsDefined()) {
      problems_.push_back(Key(path, old_key) + ": expected only " + new_key + " (its new name), " +
                          "found both");
      return;
    }
    for (const auto& f : table) {
      if (f.key != new_key) continue;
      std::visit([&](auto member) { values_.Read(value, Key(path, old_key), f, out.*member); },
                 f.member);
    }
  }

  /// The value at `key` of the mapping at `path` (undefined when absent); `key` becomes known.
  YAML::Node Take(const std::string& path, const std::string& key) {
    known_[path].insert(key);
    YAML::Node node;
    if (!MapAt(path, node)) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& map = node;
    const YAML::Node value = map[key];
    if (!value.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    YAML::Node result;
    result.reset(value);
    return result;
  }

  /// True when the mapping at `path` is given (and is a mapping).
  bool Present(const std::string& path) {
    YAML::Node node;
    return MapAt(path, node);
  }

  /// Reports the keys no table asked for.
  void ReportUnknownKeys() {
    std::vector<std::string> paths;
    for (const auto& entry : known_) paths.push_back(entry.first);
    for (const auto& path : paths) {
      YAML::Node node;
      if (!MapAt(path, node)) continue;
      const std::set<std::string>& known = known_[path];
      for (const auto& item : node) {
        const std::string key = ScalarOr(item.first);
        if (known.count(key)) continue;
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        problems_.push_back(Key(path, key) + ": unknown key; expected one of: " + list);
      }
    }
  }

  std::string Key(const std::string& path, const std::string& key = "") const {
    std::string full = prefix_;
    for (const std::string& part : {path, key}) {
      if (part.empty()) continue;
      full += (full.empty() ? "" : ".") + part;
    }
    return full;
  }

 private:
  // The mapping at `path` into `out`: false when absent, null or not a mapping (reported once).
  bool MapAt(const std::string& path, YAML::Node& out) {
    known_[path];
    YAML::Node found;
    if (path.empty()) {
      found.reset(root_);
    } else {
      const std::size_t dot = path.find_last_of('.');
      const std::string parent = dot == std::string::npos ? "" : path.substr(0, dot);
      const std::string leaf = dot == std::string::npos ? path : path.substr(dot + 1);
      known_[parent].insert(leaf);
      YAML::Node parent_node;
      if (!MapAt(parent, parent_node)) return false;
      const YAML::Node& map = parent_node;
      const YAML::Node child = map[leaf];  // const lookup: never inserts the key.
      if (!child.IsDefined()) return false;
      found.reset(child);
    }
    if (!found.IsDefined() || found.IsNull()) return false;
    if (!found.IsMap()) {
      if (reported_.insert(path).second) {
        const std::string key = Key(path);
        problems_.push_back((key.empty() ? std::string("document") : key) +
                            ": expected a mapping, found " + Describe(found));
      }
      return false;
    }
    out.reset(found);
    return true;
  }

  YAML::Node root_;
  std::string prefix_;
  std::vector<std::string>& problems_;
  ValueReader values_;
  std::map<std::string, std::set<std::string>> known_;  // path -> keys it may hold.
  std::set<std::string> reported_;
};

// ---- duplicated keys (yaml-cpp keeps them all in a mapping; a lookup sees the first) -----------

void FindDuplicates(const YAML::Node& node, const std::string& path,
                    std::vector<std::string>& problems) {
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      FindDuplicates(node[i], path + "[" + std::to_string(i) + "]", problems);
    }
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, YAML::Mark> seen;
  for (const auto& item : node) {
    const std::string key = ScalarOr(item.first);
    const std::string full = path.empty() ? key : path + "." + key;
    const YAML::Mark mark = item.first.Mark();
    const auto [first, inserted] = seen.emplace(key, mark);
    if (!inserted) {
      const bool section = item.second.IsMap();
      problems.push_back(full + ": line " + std::to_string(mark.line + 1) + ": duplicated " +
                         (section ? "section" : "key") + " (first at line " +
                         std::to_string(first->second.line + 1) +
                         "); expected each key once in a mapping (merge the two)");
      continue;
    }
    FindDuplicates(item.second, full, problems);
  }
}

void ReadSlaves(TreeReader& root, std::vector<SlaveConfig>& slaves,
                std::vector<std::string>& problems) {
  const YAML::Node list = root.Take("", "slaves");
  if (!list.IsDefined() || list.IsNull()) return;
  if (!list.IsSequence()) {
    problems.push_back("slaves: expected a list of slave entries, found " + Describe(list));
    return;
  }
  slaves.clear();
  for (std::size_t i = 0; i < list.size(); ++i) {
    SlaveConfig slave;
    slave.id = static_cast<int>(i) + 1;
    TreeReader entry(list[i], "slaves[" + std::to_string(i) + "]", problems);
    sections::VisitSlave(slave, entry);
    entry.ReportUnknownKeys();
    slaves.push_back(slave);
  }
}

TeleopConfig Parse(const YAML::Node& document, std::vector<std::string>& problems) {
  TeleopConfig config;
  TreeReader root(document, "", problems);
  sections::VisitSections(config, root);
  sections::VisitSections(config, [&](const std::string& path, const auto& table, auto& out) {
    for (const auto& alias : sections::Aliases()) {
      if (path == alias.section) root.Alias(path, alias.old_key, alias.new_key, table, out);
    }
  });
  ReadSlaves(root, config.slaves, problems);
  TrajectoryConfig& t = config.trajectory;
  if (t.curve.type == "recording") {
    if (root.Present("trajectory.speed") && t.speed.type != "recording") {
      problems.push_back("trajectory.speed.type: expected 'recording' (the curve is a recording, "
                         "its speeds guide), found '" + t.speed.type + "'");
    }
    t.speed.type = "recording";
    if (t.curve.file.empty()) {
      problems.push_back(
          "trajectory.curve.file: expected the path of a recording (curve type 'recording'), "
          "found none");
    }
  }
  root.ReportUnknownKeys();
  return config;
}

// ---- validation -------------------------------------------------------------------------------

void Require(std::vector<std::string>& problems, bool ok, const std::string& key,
             const std::string& expected, const std::string& found) {
  if (!ok) problems.push_back(key + ": expected " + expected + ", found " + found);
}

void AppendCore(std::vector<std::string>& problems, const std::string& prefix,
                const core::ProblemList& list) {
  for (const auto& problem : list.problems()) problems.push_back(prefix + "." + problem);
}

bool Reported(const std::vector<std::string>& problems, const std::string& key) {
  for (const auto& p : problems) {
    if (p.compare(0, key.size() + 1, key + ":") == 0) return true;
    if (p.compare(0, key.size() + 1, key + ".") == 0) return true;
    if (p.compare(0, key.size() + 1, key + "[") == 0) return true;
  }
  return false;
}

/// The schema's range and choices of one key (the core's message, when it gave one, stays alone).
class RangeChecker {
 public:
  explicit RangeChecker(std::vector<std::string>& problems) : problems_(problems) {}

  template <class S>
  void operator()(const std::string& prefix, const schema::Table<S>& table, const S& value) {
    for (const auto& f : table) {
      const std::string key = prefix.empty() ? f.key : prefix + "." + f.key;
      if (Reported(problems_, key)) continue;
      std::visit([&](auto member) { Check(key, f, value.*member); }, f.member);
    }
  }

 private:
  template <class S>
  void Check(const std::string& key, const Field<S>& f, double v) {
    Require(problems_, f.range.Contains(v), key, sections::Expected(false, f.range, f.unit),
            core::FormatNumber(v));
  }
  template <class S>
  void Check(const std::string& key, const Field<S>& f, int v) {
    bool ok = f.range.Contains(v);
    if (!f.choices.empty()) {
      ok = false;
      for (const auto& c : f.choices) ok = ok || c == std::to_string(v);
      Require(problems_, ok, key, sections::OneOf(f.choices), std::to_string(v));
      return;
    }
    Require(problems_, ok, key, sections::Expected(true, f.range, f.unit), std::to_string(v));
  }
  template <class S>
  void Check(const std::string& key, const Field<S>& f, const std::string& v) {
    if (f.choices.empty()) return;
    bool ok = false;
    for (const auto& c : f.choices) ok = ok || c == v;
    Require(problems_, ok, key, sections::OneOf(f.choices), "'" + v + "'");
  }
  template <class S>
  void Check(const std::string& key, const Field<S>& f, const Vec3& v) {
    const bool ok = f.range.Contains(v.x()) && f.range.Contains(v.y()) && f.range.Contains(v.z());
    const std::string bounds = f.range.Text();
    const std::string unit = f.unit[0] ? std::string(" in ") + f.unit : "";
    Require(problems_, ok, key,
            bounds.empty() ? "finite numbers" + unit : "coordinates " + bounds + unit,
            core::FormatVector(v));
  }
  template <class S>
  void Check(const std::string& key, const Field<S>& f, const std::vector<double>& v) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      Require(problems_, f.range.Contains(v[i]), key + "[" + std::to_string(i) + "]",
              sections::Expected(false, f.range, f.unit), core::FormatNumber(v[i]));
    }
  }
  template <class S>
  void Check(const std::string& key, const Field<S>& f, const std::vector<Vec3>& v) {
    for (std::size_t i = 0; i < v.size(); ++i) Check(key + "[" + std::to_string(i) + "]", f, v[i]);
  }
  template <class S>
  void Check(const std::string& key, const Field<S>& f, const schema::Clutch& v) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      for (std::size_t j = 0; j < 2; ++j) {
        Require(problems_, f.range.Contains(v[i][j]),
                key + "[" + std::to_string(i) + "][" + std::to_string(j) + "]",
                sections::Expected(false, f.range, f.unit), core::FormatNumber(v[i][j]));
      }
    }
  }
  template <class S>
  void Check(const std::string&, const Field<S>&, bool) {}
  template <class S>
  void Check(const std::string&, const Field<S>&, core::FixtureKind) {}

  std::vector<std::string>& problems_;
};

/// True when `value` of `key` passed the checks so far (rules built on it can be applied).
bool Valid(const std::vector<std::string>& problems, const std::string& key) {
  return !Reported(problems, key);
}

void ReplaceAll(std::string& text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
}

/// Rules that join two sections, each as the node that depends on them applies it.
void CrossSectionRules(const TeleopConfig& c, std::vector<std::string>& problems) {
  const bool master_rate_ok = Valid(problems, "master.rate_hz");
  const bool slave_rate_ok = Valid(problems, "slave.rate_hz");
  if (master_rate_ok) {
    const double period_ms = 1000.0 / c.master.rate_hz;
    const std::string period = "one period of master.rate_hz (" + core::FormatNumber(period_ms) +
                               " ms)";
    auto longer = [&](double v, const char* key) {
      if (!Valid(problems, key)) return;
      Require(problems, v > period_ms, key, "more than " + period, core::FormatNumber(v));
    };
    longer(c.master.watchdog_ms, "master.watchdog_ms");  // Else it trips between two commands.
    longer(c.proxy.master_timeout_ms, "proxy.master_timeout_ms");
    longer(c.slave.proxy_timeout_ms, "slave.proxy_timeout_ms");  // The proxy steps at that rate.
    if (Valid(problems, "engine.max_step")) {
      Require(problems, c.engine.max_step * 1000.0 >= period_ms, "engine.max_step",
              "at least " + period + " in s, or every step of the proxy is cut short",
              core::FormatNumber(c.engine.max_step));
    }
  }
  if (slave_rate_ok && Valid(problems, "proxy.slave_timeout_ms")) {
    const double period_ms = 1000.0 / c.slave.rate_hz;
    Require(problems, c.proxy.slave_timeout_ms > period_ms, "proxy.slave_timeout_ms",
            "more than one period of slave.rate_hz (" + core::FormatNumber(period_ms) + " ms)",
            core::FormatNumber(c.proxy.slave_timeout_ms));
  }
  if (Valid(problems, "sim.rate_hz") && Valid(problems, "engine.max_step")) {
    const double period_s = 1.0 / c.sim.rate_hz;
    Require(problems, c.engine.max_step >= period_s, "engine.max_step",
            "at least one period of sim.rate_hz (" + core::FormatNumber(period_s) + " s)",
            core::FormatNumber(c.engine.max_step));
  }
}

void Validate(const TeleopConfig& c, std::vector<std::string>& problems) {
  // 1. The core's own rules (their messages name the paper's symbols).
  AppendCore(problems, "engine", c.engine.Validate());
  AppendCore(problems, "master_plant", c.master_plant.Validate());
  AppendCore(problems, "human_operator", c.human_operator.Problems());
  AppendCore(problems, "trajectory.guidance", c.trajectory.guidance.Validate());
  AppendCore(problems, "trajectory.demonstration", c.trajectory.demonstration.Validate());
  AppendCore(problems, "dds", dds::Validate(c.dds));  // The rule the participant applies.
  // 2. Every slave as slave_node runs it: its tremor filter samples at slave.rate_hz.
  const schema::Range rates = schema::Closed(schema::kMinRateHz, schema::kMaxRateHz);
  const bool slave_rate_ok = rates.Contains(c.slave.rate_hz);
  for (std::size_t i = 0; i < c.slaves.size(); ++i) {
    const SlaveConfig& slave = c.slaves[i];
    const std::string key = "slaves[" + std::to_string(i) + "]";
    // A bad rate is reported as slave.rate_hz; the filter is then checked at the default rate.
    const core::SlaveChannelParams channel =
        SlaveChannelParamsFor(slave, slave_rate_ok ? c.slave : SlaveNodeConfig{});
    const core::ProblemList channel_problems = channel.Validate();
    for (std::string p : channel_problems.problems()) {
      if (slave_rate_ok) {
        ReplaceAll(p, "the sample rate",
                   "slave.rate_hz = " + core::FormatNumber(c.slave.rate_hz) + " Hz");
      }
      problems.push_back(key + "." + p);
    }
    AppendCore(problems, key + ".plant", slave.plant.Validate());
    AppendCore(problems, key + ".wall", slave.wall.Validate());
  }
  // 3. The schema's physical ranges and choices, where the core said nothing.
  RangeChecker ranges(problems);
  sections::VisitSections(c, ranges);
  for (std::size_t i = 0; i < c.slaves.size(); ++i) {
    const std::string key = "slaves[" + std::to_string(i) + "]";
    sections::VisitSlave(c.slaves[i], [&](const std::string& path, const auto& table,
                                          const auto& value) {
      ranges(path.empty() ? key : key + "." + path, table, value);
    });
  }
  // 4. Rules no single key states.
  if (!c.op.tremor_direction.allFinite() || c.op.tremor_direction.norm() < 1e-9) {
    if (Valid(problems, "operator.tremor_direction")) {
      problems.push_back("operator.tremor_direction: expected a finite non-zero direction, found " +
                         core::FormatVector(c.op.tremor_direction));
    }
  }
  for (std::size_t i = 0; i < c.op.clutch.size(); ++i) {
    const auto& interval = c.op.clutch[i];
    const std::string key = "operator.clutch[" + std::to_string(i) + "]";
    if (!Valid(problems, key)) continue;
    Require(problems, interval[1] > interval[0], key + "[1]",
            "a release time after the press time " + core::FormatNumber(interval[0]) + " s",
            core::FormatNumber(interval[1]));
  }
  if (c.slaves.size() > static_cast<std::size_t>(kMaxSlaves)) {
    problems.push_back("slaves: expected at most " + std::to_string(kMaxSlaves) +
                       " entries (the proxy's fixed slave table), found " +
                       std::to_string(c.slaves.size()));
  }
  std::set<int> ids;
  for (std::size_t i = 0; i < c.slaves.size(); ++i) {
    if (!ids.insert(c.slaves[i].id).second) {
      problems.push_back("slaves[" + std::to_string(i) + "].id: expected an id no other slave has, "
                         "found " + std::to_string(c.slaves[i].id) + " again");
    }
  }
  // 5. Rules across sections.
  CrossSectionRules(c, problems);
}

std::string JoinProblems(const std::string& origin, const std::vector<std::string>& problems) {
  std::string message = origin + ": invalid configuration (" + std::to_string(problems.size()) +
                        (problems.size() == 1 ? " problem" : " problems") + ")";
  for (const auto& p : problems) message += "\n  " + p;
  return message;
}

}  // namespace

namespace {
// Replaces a `recording` curve by the polyline and sampled speed of its demonstration.
void ResolveRecording(TrajectoryConfig& t, const std::string& base_dir,
                      std::vector<std::string>& problems) {
  if (t.curve.type != "recording") return;
  std::string path = t.curve.file;
  if (!path.empty() && path[0] != '/' && !base_dir.empty()) path = base_dir + "/" + path;
  try {
    const recording::Recording rec = recording::ReadRecording(path);
    const core::Demonstration demo = core::BuildDemonstration(rec.samples, t.demonstration);
    t.curve.type = "polyline";
    t.curve.closed = false;
    t.curve.points = demo.path.samples();
    t.speed = SpeedConfig{};
    t.speed.type = "sampled";
    t.speed.s = demo.speed.s;
    t.speed.values = demo.speed.speed;
    t.pauses = demo.pauses;
  } catch (const recording::RecordingError& error) {
    problems.push_back("trajectory.curve.file: " + std::string(error.what()));
  } catch (const core::ParameterError& error) {
    for (const auto& p : error.problems())
      problems.push_back("trajectory.curve.file: " + path + ": " + p);
  }
}
}  // namespace

TeleopConfig LoadConfigText(const std::string& yaml_text, const std::string& origin,
                            const std::string& base_dir) {
  YAML::Node document;
  try {
    document = YAML::Load(yaml_text);
  } catch (const YAML::Exception& error) {
    throw ConfigError(origin + ": not valid YAML: " + error.what());
  }
  if (document.IsNull()) {
    throw ConfigError(origin + ": empty configuration (no key at all); expected at least one "
                      "section, or `{}` for every default");
  }
  std::vector<std::string> problems;
  FindDuplicates(document, "", problems);
  TeleopConfig config = Parse(document, problems);
  if (problems.empty()) Validate(config, problems);
  if (problems.empty()) ResolveRecording(config.trajectory, base_dir, problems);
  if (problems.empty()) {
    try {
      BuildGuidanceField(config.trajectory);
    } catch (const ConfigError& error) {
      problems.push_back(error.what());
    }
  }
  if (!problems.empty()) throw ConfigError(JoinProblems(origin, problems));
  return config;
}

TeleopConfig LoadConfigFile(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw ConfigError(path + ": cannot open the configuration file");
  std::stringstream text;
  text << file.rdbuf();
  const std::size_t slash = path.find_last_of('/');
  return LoadConfigText(text.str(), path, slash == std::string::npos ? "." : path.substr(0, slash));
}

core::SlaveChannelParams SlaveChannelParamsFor(const SlaveConfig& slave,
                                               const SlaveNodeConfig& node) {
  core::SlaveChannelParams params = slave.channel;
  params.tremor.sample_rate = node.rate_hz;  // The filter runs once per slave cycle.
  return params;
}

std::shared_ptr<const core::GuidanceField> BuildGuidanceField(const TrajectoryConfig& t) {
  std::string part = "trajectory.curve";
  try {
    const CurveConfig& c = t.curve;
    auto make_curve = [&]() -> core::Curve {
      if (c.type == "line") return core::LineSegment(c.start, c.end);
      if (c.type == "circle") return core::Circle(c.centre, c.normal, c.radius, c.reference);
      if (c.type == "helix")
        return core::Helix(c.base, c.axis, c.radius, c.pitch, c.turns, c.reference);
      if (c.type == "polyline") return core::Polyline(c.points, c.closed);
      throw core::ParameterError({"type: expected one of line, circle, helix, polyline, found '" +
                                  c.type + "'"});
    };
    core::Curve curve = make_curve();
    part = "trajectory.speed";
    const SpeedConfig& v = t.speed;
    auto make_speed = [&]() -> core::SpeedProfile {
      if (v.type == "constant") return core::ConstantSpeed{v.speed};
      if (v.type == "cosine") return core::CosineSpeed{v.mean, v.amplitude, v.cycles, v.phase};
      if (v.type == "sampled") return core::SampledSpeed{v.s, v.values};
      if (v.type == "axis_cosine")
        return core::AxisCosineSpeed{v.origin, v.axis,      v.x_start, v.x_end,
                                     v.mean,   v.amplitude, v.cycles,  v.phase};
      throw core::ParameterError(
          {"type: expected one of constant, cosine, sampled, axis_cosine, found '" + v.type +
           "'"});
    };
    core::SpeedProfile speed = make_speed();
    part = "trajectory.guidance";
    return std::make_shared<const core::GuidanceField>(std::move(curve), std::move(speed),
                                                       t.guidance);
  } catch (const core::ParameterError& error) {
    std::string message;
    for (const auto& p : error.problems()) message += (message.empty() ? "" : "\n  ") + part + "." + p;
    throw ConfigError(message);
  }
}

}  // namespace teleop::config

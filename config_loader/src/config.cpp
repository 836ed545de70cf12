#include <teleop/config/config.hpp>
#include <teleop/config/hosts_config.hpp>

#include <yaml-cpp/yaml.h>

#include "hosts_reader.hpp"
#include "sections.hpp"
#include "yaml_tree.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <variant>

namespace teleop::config {
namespace {

using core::Vec3;
using yaml_tree::Describe;
using yaml_tree::FindDuplicates;
using yaml_tree::TreeReader;
template <class S>
using Field = schema::Field<S>;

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

TeleopConfig Parse(const YAML::Node& document, std::vector<std::string>& problems,
                   HostsConfig& hosts) {
  TeleopConfig config;
  TreeReader root(document, "", problems);
  sections::VisitSections(config, root);
  sections::VisitSections(config, [&](const std::string& path, const auto& table, auto& out) {
    for (const auto& alias : sections::Aliases()) {
      if (path == alias.section) root.Alias(path, alias.old_key, alias.new_key, table, out);
    }
  });
  ReadSlaves(root, config.slaves, problems);
  ReadHosts(root, hosts, problems);  // The launcher's section (hosts_config.hpp).
  // A recording curve takes its speeds from the recording: an absent speed section means that.
  TrajectoryConfig& t = config.trajectory;
  if (t.curve.kind == core::CurveKind::kRecording && !root.Present("trajectory.speed")) {
    t.speed.kind = core::SpeedKind::kRecording;
  }
  // The simulated master's damper is physical: the master's passivity observer counts half of
  // it unless the file says otherwise; the other half is the margin that still brings a released
  // device to rest (docs/passivity.md, "Transparency"). Other devices: 0 unless given.
  bool damping_given = false;
  if (document.IsMap()) {
    const YAML::Node passivity = document["passivity"];  // const: absent keys are not added.
    damping_given =
        passivity.IsDefined() && passivity.IsMap() && passivity["device_damping"].IsDefined();
  }
  if (!damping_given && config.master.device == "simulated") {
    config.passivity.controller.device_damping = 0.5 * config.master_plant.damping;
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
  template <class S>
  void Check(const std::string&, const Field<S>&, core::CurveKind) {}
  template <class S>
  void Check(const std::string&, const Field<S>&, core::SpeedKind) {}

  std::vector<std::string>& problems_;
};

/// True when `value` of `key` passed the checks so far (rules built on it can be applied).
bool Valid(const std::vector<std::string>& problems, const std::string& key) {
  return !Reported(problems, key);
}

void ReplaceAll(std::string& text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos;
       at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
}

/// Rules that join two sections, each as the node that depends on them applies it.
void CrossSectionRules(const TeleopConfig& c, std::vector<std::string>& problems) {
  const bool master_rate_ok = Valid(problems, "master.rate_hz");
  const bool slave_rate_ok = Valid(problems, "slave.rate_hz");
  if (master_rate_ok) {
    const double period_ms = 1000.0 / c.master.rate_hz;
    const std::string period =
        "one period of master.rate_hz (" + core::FormatNumber(period_ms) + " ms)";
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
  if (c.master.device == "plugin" && c.master.device_plugin.empty()) {
    problems.push_back(
        "master.device_plugin: expected the path of a device plugin (.so) for "
        "master.device: plugin, found nothing");
  }
  if (c.master.device == "replay" && c.master.replay_file.empty()) {
    problems.push_back(
        "master.replay_file: expected a recording or CSV file for "
        "master.device: replay, found nothing");
  }
  if (c.master.device == "simulated" && Valid(problems, "passivity.device_damping") &&
      Valid(problems, "master_plant.damping")) {
    Require(problems, c.passivity.controller.device_damping <= c.master_plant.damping,
            "passivity.device_damping",
            "at most master_plant.damping (" + core::FormatNumber(c.master_plant.damping) +
                " N s/m): the simulated device dissipates no more",
            core::FormatNumber(c.passivity.controller.device_damping));
  }
  if (Valid(problems, "sim.rate_hz") && Valid(problems, "engine.max_step")) {
    const double period_s = 1.0 / c.sim.rate_hz;
    Require(problems, c.engine.max_step >= period_s, "engine.max_step",
            "at least one period of sim.rate_hz (" + core::FormatNumber(period_s) + " s)",
            core::FormatNumber(c.engine.max_step));
  }
}

void Validate(const TeleopConfig& c, const HostsConfig& hosts, std::vector<std::string>& problems) {
  // 1. The core's own rules (their messages name the paper's symbols).
  AppendCore(problems, "engine", c.engine.Validate());
  AppendCore(problems, "master_plant", c.master_plant.Validate());
  AppendCore(problems, "passivity", c.passivity.Validate());
  AppendCore(problems, "human_operator", c.human_operator.Problems());
  // The trajectory description: curve, speed, guidance, demonstration (a recording is not read).
  AppendCore(problems, "trajectory", c.trajectory.Validate());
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
    sections::VisitSlave(c.slaves[i],
                         [&](const std::string& path, const auto& table, const auto& value) {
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
      problems.push_back("slaves[" + std::to_string(i) +
                         "].id: expected an id no other slave has, "
                         "found " +
                         std::to_string(c.slaves[i].id) + " again");
    }
  }
  // 5. Rules across sections.
  CrossSectionRules(c, problems);
  AppendLinkProblems(c.link, c.dds, problems);
  AppendRos2MirrorProblems(c.ros2_mirror, problems);
  AppendRealtimeProblems(c.realtime, problems);
  AppendHostsProblems(c, hosts, problems);
}

std::string JoinProblems(const std::string& origin, const std::vector<std::string>& problems) {
  std::string message = origin + ": invalid configuration (" + std::to_string(problems.size()) +
                        (problems.size() == 1 ? " problem" : " problems") + ")";
  for (const auto& p : problems) message += "\n  " + p;
  return message;
}

}  // namespace

namespace {
// A recording's path, relative to the configuration file, made usable from anywhere (no I/O).
void ResolveRecordingPath(TrajectoryConfig& t, const std::string& base_dir) {
  std::string& file = t.curve.file;
  if (t.curve.kind != core::CurveKind::kRecording || file.empty()) return;
  if (file[0] != '/' && !base_dir.empty()) file = base_dir + "/" + file;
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
    throw ConfigError(origin +
                      ": empty configuration (no key at all); expected at least one "
                      "section, or `{}` for every default");
  }
  std::vector<std::string> problems;
  FindDuplicates(document, "", problems);
  HostsConfig hosts;
  TeleopConfig config = Parse(document, problems, hosts);
  if (problems.empty()) Validate(config, hosts, problems);
  if (problems.empty()) ResolveRecordingPath(config.trajectory, base_dir);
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

}  // namespace teleop::config

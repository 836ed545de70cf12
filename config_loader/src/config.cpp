#include <teleop/config/config.hpp>

#include <teleop/recording/recording.hpp>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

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

/// One YAML mapping being read: remembers which keys were asked for, so the rest are reported as
/// unknown, and records every type problem with its full key path.
class Section {
 public:
  Section(YAML::Node node, std::string path, std::vector<std::string>& problems)
      : node_(std::move(node)), path_(std::move(path)), problems_(problems) {
    present_ = node_.IsDefined() && node_.IsMap();
    if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
      problems_.push_back((path_.empty() ? std::string("document") : path_) +
                          ": expected a mapping, found " + Describe(node_));
    }
  }
  Section(const Section&) = delete;
  ~Section() {
    if (!present_) return;
    for (const auto& item : node_) {
      const std::string key = item.first.as<std::string>();
      if (!known_.count(key)) {
        std::string list;
        for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
        problems_.push_back(Key(key) + ": unknown key; expected one of: " + list);
      }
    }
  }

  void Get(const std::string& key, double& out) {
    YAML::Node value;
    if (!Find(key, value)) return;
    try {
      if (!value.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<double>();
    } catch (const YAML::Exception&) {
      Bad(key, "a number", value);
    }
  }
  void Get(const std::string& key, int& out) {
    YAML::Node value;
    if (!Find(key, value)) return;
    try {
      if (!value.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<int>();
    } catch (const YAML::Exception&) {
      Bad(key, "an integer", value);
    }
  }
  void Get(const std::string& key, bool& out) {
    YAML::Node value;
    if (!Find(key, value)) return;
    try {
      if (!value.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<bool>();
    } catch (const YAML::Exception&) {
      Bad(key, "true or false", value);
    }
  }
  void Get(const std::string& key, std::string& out) {
    YAML::Node value;
    if (!Find(key, value)) return;
    if (!value.IsScalar()) return Bad(key, "a string", value);
    out = value.Scalar();
  }
  void Get(const std::string& key, Vec3& out) {
    YAML::Node value;
    if (!Find(key, value)) return;
    if (!ReadVec3(value, out)) Bad(key, "a list of 3 numbers [x, y, z]", value);
  }
  void Get(const std::string& key, std::vector<double>& out) {
    YAML::Node value;
    if (!Find(key, value)) return;
    try {
      if (!value.IsSequence()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<std::vector<double>>();
    } catch (const YAML::Exception&) {
      Bad(key, "a list of numbers", value);
    }
  }
  void Get(const std::string& key, std::vector<Vec3>& out) {
    YAML::Node value;
    if (!Find(key, value)) return;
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
  /// The sub-mapping at `key`, or an undefined node when the key is absent.
  YAML::Node Child(const std::string& key) {
    YAML::Node value;
    Find(key, value);
    return value;
  }
  std::string ChildPath(const std::string& key) const { return Key(key); }

 private:
  static bool ReadVec3(const YAML::Node& value, Vec3& out) {
    if (!value.IsSequence() || value.size() != 3) return false;
    try {
      for (int i = 0; i < 3; ++i) out[i] = value[i].as<double>();
    } catch (const YAML::Exception&) {
      return false;
    }
    return true;
  }
  // True when `key` is present (its value may still be null); never adds the key to the node.
  bool Find(const std::string& key, YAML::Node& value) {
    known_.insert(key);
    if (!present_) return false;
    const YAML::Node& map = node_;
    const YAML::Node found = map[key];  // const lookup: never inserts the key.
    if (!found.IsDefined()) return false;
    value.reset(found);  // reset: Node::operator= would write into the referenced node.
    return true;
  }
  std::string Key(const std::string& key) const {
    if (path_.empty()) return key;
    return key.empty() ? path_ : path_ + "." + key;
  }
  void Bad(const std::string& key, const std::string& expected, const YAML::Node& value) {
    problems_.push_back(Key(key) + ": expected " + expected + ", found " + Describe(value));
  }

  YAML::Node node_;
  bool present_ = false;
  std::string path_;
  std::vector<std::string>& problems_;
  std::set<std::string> known_;
};

void Require(std::vector<std::string>& problems, bool ok, const std::string& key,
             const std::string& expected, double found) {
  if (!ok) problems.push_back(key + ": expected " + expected + ", found " + core::FormatNumber(found));
}

void AppendCore(std::vector<std::string>& problems, const std::string& prefix,
                const core::ProblemList& list) {
  for (const auto& problem : list.problems()) problems.push_back(prefix + "." + problem);
}

void ReadEngine(Section& root, const std::string& key, core::EngineParams& engine,
                std::vector<std::string>& problems) {
  Section section(root.Child(key), root.ChildPath(key), problems);
  {
    Section s(section.Child("coupling"), section.ChildPath("coupling"), problems);
    s.Get("stiffness", engine.coupling.stiffness);
    s.Get("damping", engine.coupling.damping);
  }
  {
    Section s(section.Child("admittance"), section.ChildPath("admittance"), problems);
    s.Get("velocity_scale", engine.admittance.velocity_scale);
    s.Get("speed_gain", engine.admittance.speed_gain);
    s.Get("min_speed_factor", engine.admittance.min_speed_factor);
    s.Get("max_speed_factor", engine.admittance.max_speed_factor);
    s.Get("speed_filter_cutoff", engine.admittance.speed_filter_cutoff);
  }
  {
    Section s(section.Child("active"), section.ChildPath("active"), problems);
    s.Get("velocity_gain", engine.active.velocity_gain);
    s.Get("direction_force", engine.active.direction_force);
  }
  {
    Section s(section.Child("passive"), section.ChildPath("passive"), problems);
    s.Get("preferred_gain", engine.passive.preferred_gain);
    s.Get("attenuation", engine.passive.attenuation);
  }
  section.Get("switch_ramp_time", engine.switch_ramp_time);
  section.Get("max_step", engine.max_step);
}

void ReadTrajectory(Section& root, const std::string& key, TrajectoryConfig& trajectory,
                    std::vector<std::string>& problems) {
  Section section(root.Child(key), root.ChildPath(key), problems);
  {
    CurveConfig& c = trajectory.curve;
    Section s(section.Child("curve"), section.ChildPath("curve"), problems);
    s.Get("type", c.type);
    s.Get("start", c.start);
    s.Get("end", c.end);
    s.Get("centre", c.centre);
    s.Get("normal", c.normal);
    s.Get("base", c.base);
    s.Get("axis", c.axis);
    s.Get("reference", c.reference);
    s.Get("radius", c.radius);
    s.Get("pitch", c.pitch);
    s.Get("turns", c.turns);
    s.Get("points", c.points);
    s.Get("closed", c.closed);
    s.Get("file", c.file);
    const std::set<std::string> types = {"line", "circle", "helix", "polyline", "recording"};
    if (!types.count(c.type)) {
      problems.push_back(s.ChildPath("type") +
                         ": expected one of line, circle, helix, polyline, recording, found '" +
                         c.type + "'");
    }
    if (c.type == "recording" && c.file.empty()) {
      problems.push_back(s.ChildPath("file") +
                         ": expected the path of a recording (curve type 'recording'), found none");
    }
  }
  {
    SpeedConfig& v = trajectory.speed;
    Section s(section.Child("speed"), section.ChildPath("speed"), problems);
    s.Get("type", v.type);
    s.Get("speed", v.speed);
    s.Get("mean", v.mean);
    s.Get("amplitude", v.amplitude);
    s.Get("cycles", v.cycles);
    s.Get("phase", v.phase);
    s.Get("s", v.s);
    s.Get("values", v.values);
    s.Get("origin", v.origin);
    s.Get("axis", v.axis);
    s.Get("x_start", v.x_start);
    s.Get("x_end", v.x_end);
    if (trajectory.curve.type == "recording") {
      const YAML::Node given = section.Child("speed");
      if (given.IsDefined() && !given.IsNull() && v.type != "recording") {
        problems.push_back(s.ChildPath("type") +
                           ": expected 'recording' (the curve is a recording, its speeds guide), "
                           "found '" + v.type + "'");
      }
      v.type = "recording";
    }
    const std::set<std::string> types = {"constant", "cosine", "sampled", "axis_cosine",
                                         "recording"};
    if (!types.count(v.type)) {
      problems.push_back(s.ChildPath("type") +
                         ": expected one of constant, cosine, sampled, axis_cosine, found '" +
                         v.type + "'");
    }
  }
  {
    Section s(section.Child("guidance"), section.ChildPath("guidance"), problems);
    s.Get("correction_gain", trajectory.guidance.correction_gain);
    s.Get("window_length", trajectory.guidance.window_length);
  }
  {
    core::DemonstrationParams& d = trajectory.demonstration;
    Section s(section.Child("demonstration"), section.ChildPath("demonstration"), problems);
    s.Get("smoothing_cutoff", d.smoothing_cutoff);
    s.Get("min_spacing", d.min_spacing);
    s.Get("bridge_pauses", d.bridge_pauses);
    s.Get("pause_speed_fraction", d.pause_speed_fraction);
    s.Get("resume_speed_fraction", d.resume_speed_fraction);
    s.Get("speed_floor_fraction", d.speed_floor_fraction);
  }
}

void ReadSlave(const YAML::Node& node, const std::string& path, SlaveConfig& slave,
               std::vector<std::string>& problems) {
  Section root(node, path, problems);
  root.Get("id", slave.id);
  core::SlaveChannelParams& c = slave.channel;
  {
    Section s(root.Child("coupling"), root.ChildPath("coupling"), problems);
    s.Get("stiffness", c.coupling.stiffness);
    s.Get("damping", c.coupling.damping);
    s.Get("force_scale", c.coupling.force_scale);
  }
  {
    Section s(root.Child("scaling"), root.ChildPath("scaling"), problems);
    // A single number scales every axis alike.
    YAML::Node scale = s.Child("scale");
    if (scale.IsDefined() && scale.IsScalar()) {
      double factor = 1.0;
      s.Get("scale", factor);
      c.scaling.scale = core::Vec3::Constant(factor);
    } else {
      s.Get("scale", c.scaling.scale);
    }
  }
  {
    Section s(root.Child("tremor"), root.ChildPath("tremor"), problems);
    s.Get("enabled", c.tremor.enabled);
    s.Get("lowpass_cutoff", c.tremor.lowpass_cutoff);
    s.Get("lowpass_order", c.tremor.lowpass_order);
    s.Get("notch_frequency", c.tremor.notch_frequency);
    s.Get("notch_bandwidth", c.tremor.notch_bandwidth);
  }
  {
    Section s(root.Child("limits"), root.ChildPath("limits"), problems);
    s.Get("box_min", c.limits.box_min);
    s.Get("box_max", c.limits.box_max);
    s.Get("max_speed", c.limits.max_speed);
    s.Get("max_force", c.limits.max_force);
  }
  {
    Section s(root.Child("plant"), root.ChildPath("plant"), problems);
    s.Get("mass", slave.plant.mass);
    s.Get("damping", slave.plant.damping);
    s.Get("substeps", slave.plant.substeps);
  }
  {
    Section s(root.Child("wall"), root.ChildPath("wall"), problems);
    s.Get("enabled", slave.wall.enabled);
    s.Get("point", slave.wall.point);
    s.Get("normal", slave.wall.normal);
    s.Get("stiffness", slave.wall.stiffness);
    s.Get("damping", slave.wall.damping);
  }
  root.Get("initial_position", slave.initial_position);
}

void ReadSlaves(Section& root, std::vector<SlaveConfig>& slaves,
                std::vector<std::string>& problems) {
  const YAML::Node list = root.Child("slaves");
  if (!list.IsDefined() || list.IsNull()) return;
  if (!list.IsSequence()) {
    problems.push_back("slaves: expected a list of slave entries, found " + Describe(list));
    return;
  }
  slaves.clear();
  for (std::size_t i = 0; i < list.size(); ++i) {
    SlaveConfig slave;
    slave.id = static_cast<int>(i) + 1;
    ReadSlave(list[i], "slaves[" + std::to_string(i) + "]", slave, problems);
    slaves.push_back(slave);
  }
}

TeleopConfig Parse(const YAML::Node& document, std::vector<std::string>& problems) {
  TeleopConfig config;
  Section root(document, "", problems);
  ReadEngine(root, "engine", config.engine, problems);
  {
    Section s(root.Child("master_plant"), "master_plant", problems);
    s.Get("mass", config.master_plant.mass);
    s.Get("damping", config.master_plant.damping);
  }
  {
    Section s(root.Child("fixture"), "fixture", problems);
    std::string kind(core::ToString(config.fixture.kind));
    s.Get("kind", kind);
    if (!core::ParseFixtureKind(kind, config.fixture.kind)) {
      problems.push_back("fixture.kind: expected one of freehand, direct_active, active, "
                         "passive, found '" + kind + "'");
    }
    s.Get("speed_guidance", config.fixture.speed_guidance);
  }
  ReadTrajectory(root, "trajectory", config.trajectory, problems);
  {
    Section s(root.Child("dds"), "dds", problems);
    s.Get("domain", config.dds.domain);
    s.Get("namespace", config.dds.name_space);
    s.Get("udp_only", config.dds.udp_only);
    s.Get("security_dir", config.dds.security_dir);
  }
  {
    Section s(root.Child("master"), "master", problems);
    s.Get("rate_hz", config.master.rate_hz);
    s.Get("watchdog_ms", config.master.watchdog_ms);
    s.Get("fade_ms", config.master.fade_ms);
    s.Get("force_limit", config.master.force_limit);
    s.Get("stale_ms", config.master.stale_ms);
    s.Get("device", config.master.device);
  }
  {
    Section s(root.Child("proxy"), "proxy", problems);
    s.Get("master_timeout_ms", config.proxy.master_timeout_ms);
    s.Get("slave_timeout_ms", config.proxy.slave_timeout_ms);
  }
  {
    Section s(root.Child("slave"), "slave", problems);
    s.Get("rate_hz", config.slave.rate_hz);
    s.Get("proxy_timeout_ms", config.slave.proxy_timeout_ms);
  }
  ReadSlaves(root, config.slaves, problems);
  {
    Section s(root.Child("operator"), "operator", problems);
    s.Get("type", config.op.type);
    s.Get("step_force", config.op.step_force);
    s.Get("step_at", config.op.step_at);
    s.Get("release_at", config.op.release_at);
    s.Get("hand_stiffness", config.op.hand_stiffness);
    s.Get("hand_damping", config.op.hand_damping);
    s.Get("lead_time", config.op.lead_time);
    s.Get("tremor_amplitude", config.op.tremor_amplitude);
    s.Get("tremor_frequency", config.op.tremor_frequency);
    s.Get("tremor_direction", config.op.tremor_direction);
    const YAML::Node clutch = s.Child("clutch");
    if (clutch.IsDefined() && !clutch.IsNull()) {
      bool ok = clutch.IsSequence();
      for (std::size_t i = 0; ok && i < clutch.size(); ++i) {
        try {
          const std::vector<double> pair = clutch[i].as<std::vector<double>>();
          if (pair.size() != 2) throw YAML::Exception(YAML::Mark(), "");
          config.op.clutch.push_back({pair[0], pair[1]});
        } catch (const YAML::Exception&) {
          problems.push_back("operator.clutch[" + std::to_string(i) +
                             "]: expected [press, release] in s, found " + Describe(clutch[i]));
        }
      }
      if (!ok) {
        problems.push_back("operator.clutch: expected a list of [press, release] pairs in s, "
                           "found " + Describe(clutch));
      }
    }
  }
  {
    Section s(root.Child("human_operator"), "human_operator", problems);
    HumanOperatorParams& h = config.human_operator;
    s.Get("visual_delay", h.visual_delay);
    s.Get("haptic_delay", h.haptic_delay);
    s.Get("bandwidth", h.bandwidth);
    s.Get("hand_mass", h.hand_mass);
    s.Get("hand_stiffness", h.hand_stiffness);
    s.Get("hand_damping", h.hand_damping);
    s.Get("relaxed_stiffness", h.relaxed_stiffness);
    s.Get("tremor_frequency", h.tremor_frequency);
    s.Get("tremor_bandwidth", h.tremor_bandwidth);
    s.Get("tremor_amplitude", h.tremor_amplitude);
    s.Get("force_noise_floor", h.force_noise_floor);
    s.Get("force_noise_fraction", h.force_noise_fraction);
    s.Get("force_noise_cutoff", h.force_noise_cutoff);
    s.Get("speed_error", h.speed_error);
    s.Get("speed_error_time", h.speed_error_time);
    s.Get("guidance_yield", h.guidance_yield);
    s.Get("path_correction_time", h.path_correction_time);
    s.Get("learning_rate", h.learning_rate);
    s.Get("memory_weight", h.memory_weight);
    s.Get("memory_bins", h.memory_bins);
    s.Get("comfortable_speed", h.comfortable_speed);
    s.Get("path_memory_error", h.path_memory_error);
    s.Get("speed_memory_error", h.speed_memory_error);
  }
  {
    Section s(root.Child("sim"), "sim", problems);
    s.Get("duration", config.sim.duration);
    s.Get("rate_hz", config.sim.rate_hz);
  }
  root.Get("initial_position", config.initial_master_position);
  return config;
}

void Validate(const TeleopConfig& c, std::vector<std::string>& problems) {
  AppendCore(problems, "engine", c.engine.Validate());
  AppendCore(problems, "master_plant", c.master_plant.Validate());
  AppendCore(problems, "human_operator", c.human_operator.Problems());
  AppendCore(problems, "trajectory.guidance", c.trajectory.guidance.Validate());
  Require(problems, c.dds.domain >= 0 && c.dds.domain <= 232, "dds.domain",
          "an integer in [0, 232]", c.dds.domain);
  for (char ch : c.dds.name_space) {
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '/')) {
      problems.push_back("dds.namespace: expected letters, digits, '_' and '/', found '" +
                         c.dds.name_space + "'");
      break;
    }
  }
  auto positive = [&](double v, const std::string& key, const std::string& unit) {
    Require(problems, std::isfinite(v) && v > 0.0, key, "a finite value > 0 " + unit, v);
  };
  positive(c.master.rate_hz, "master.rate_hz", "Hz");
  positive(c.master.watchdog_ms, "master.watchdog_ms", "ms");
  Require(problems, std::isfinite(c.master.fade_ms) && c.master.fade_ms >= 0.0, "master.fade_ms",
          "a finite value >= 0 ms", c.master.fade_ms);
  positive(c.master.force_limit, "master.force_limit", "N");
  positive(c.master.stale_ms, "master.stale_ms", "ms");
  if (c.master.device != "simulated") {
    problems.push_back("master.device: expected 'simulated', found '" + c.master.device + "'");
  }
  positive(c.proxy.master_timeout_ms, "proxy.master_timeout_ms", "ms");
  positive(c.proxy.slave_timeout_ms, "proxy.slave_timeout_ms", "ms");
  positive(c.slave.rate_hz, "slave.rate_hz", "Hz");
  positive(c.slave.proxy_timeout_ms, "slave.proxy_timeout_ms", "ms");
  const std::set<std::string> operators = {"step", "zero", "tracking"};
  if (!operators.count(c.op.type)) {
    problems.push_back("operator.type: expected one of step, zero, tracking, found '" + c.op.type +
                       "'");
  }
  if (!c.op.step_force.allFinite()) {
    problems.push_back("operator.step_force: expected finite numbers in N, found " +
                       core::FormatVector(c.op.step_force));
  }
  Require(problems, std::isfinite(c.op.step_at) && c.op.step_at >= 0.0, "operator.step_at",
          "a finite time >= 0 s", c.op.step_at);
  Require(problems, std::isfinite(c.op.release_at), "operator.release_at",
          "a finite time in s (< 0: never)", c.op.release_at);
  Require(problems, std::isfinite(c.op.hand_stiffness) && c.op.hand_stiffness >= 0.0,
          "operator.hand_stiffness", "a finite value >= 0 N/m", c.op.hand_stiffness);
  Require(problems, std::isfinite(c.op.hand_damping) && c.op.hand_damping >= 0.0,
          "operator.hand_damping", "a finite value >= 0 N s/m", c.op.hand_damping);
  Require(problems, std::isfinite(c.op.lead_time) && c.op.lead_time >= 0.0, "operator.lead_time",
          "a finite value >= 0 s", c.op.lead_time);
  for (std::size_t i = 0; i < c.op.clutch.size(); ++i) {
    const auto& interval = c.op.clutch[i];
    Require(problems,
            std::isfinite(interval[0]) && std::isfinite(interval[1]) && interval[0] >= 0.0 &&
                interval[1] > interval[0],
            "operator.clutch[" + std::to_string(i) + "][1]",
            "a release time after the press time " + core::FormatNumber(interval[0]) + " s",
            interval[1]);
  }
  Require(problems, std::isfinite(c.op.tremor_amplitude) && c.op.tremor_amplitude >= 0.0,
          "operator.tremor_amplitude", "a finite force >= 0 N", c.op.tremor_amplitude);
  Require(problems, std::isfinite(c.op.tremor_frequency) && c.op.tremor_frequency > 0.0,
          "operator.tremor_frequency", "a finite frequency > 0 Hz", c.op.tremor_frequency);
  if (!c.op.tremor_direction.allFinite() || c.op.tremor_direction.norm() < 1e-9) {
    problems.push_back("operator.tremor_direction: expected a finite non-zero direction, found " +
                       core::FormatVector(c.op.tremor_direction));
  }
  if (c.slaves.size() > static_cast<std::size_t>(kMaxSlaves)) {
    problems.push_back("slaves: expected at most " + std::to_string(kMaxSlaves) +
                       " entries (the proxy's fixed slave table), found " +
                       std::to_string(c.slaves.size()));
  }
  std::set<int> ids;
  for (std::size_t i = 0; i < c.slaves.size(); ++i) {
    const SlaveConfig& slave = c.slaves[i];
    const std::string key = "slaves[" + std::to_string(i) + "]";
    Require(problems, slave.id >= 1, key + ".id", "an integer >= 1", slave.id);
    if (!ids.insert(slave.id).second) {
      problems.push_back(key + ".id: expected an id no other slave has, found " +
                         std::to_string(slave.id) + " again");
    }
    AppendCore(problems, key, slave.channel.Validate());
    AppendCore(problems, key + ".plant", slave.plant.Validate());
    AppendCore(problems, key + ".wall", slave.wall.Validate());
    if (!slave.initial_position.allFinite()) {
      problems.push_back(key + ".initial_position: expected finite numbers in m, found " +
                         core::FormatVector(slave.initial_position));
    }
  }
  AppendCore(problems, "trajectory.demonstration", c.trajectory.demonstration.Validate());
  positive(c.sim.duration, "sim.duration", "s");
  positive(c.sim.rate_hz, "sim.rate_hz", "Hz");
  if (!c.initial_master_position.allFinite()) {
    problems.push_back("initial_position: expected finite numbers in m, found " +
                       core::FormatVector(c.initial_master_position));
  }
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
  std::vector<std::string> problems;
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

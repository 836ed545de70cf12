#include <teleop/dds/convert.hpp>

#include <cmath>
#include <utility>
#include <vector>

namespace teleop::dds {

teleop_msgs::msg::Trajectory ToMessage(const config::TrajectoryConfig& t,
                                       unsigned long long revision) {
  if (t.curve.type == "recording" || t.speed.type == "recording") {
    throw config::ConfigError("trajectory: 'recording' curves and speeds cannot be published "
                              "yet; convert the recording to a polyline / sampled profile");
  }
  teleop_msgs::msg::Trajectory m;
  m.revision(revision);
  m.curve_type(t.curve.type);
  FromVec3(t.curve.start, m.start());
  FromVec3(t.curve.end, m.end());
  FromVec3(t.curve.centre, m.centre());
  FromVec3(t.curve.normal, m.normal());
  FromVec3(t.curve.base, m.base());
  FromVec3(t.curve.axis, m.axis());
  FromVec3(t.curve.reference, m.reference());
  m.radius(t.curve.radius);
  m.pitch(t.curve.pitch);
  m.turns(t.curve.turns);
  m.points().reserve(3 * t.curve.points.size());
  for (const core::Vec3& p : t.curve.points) {
    m.points().push_back(p.x());
    m.points().push_back(p.y());
    m.points().push_back(p.z());
  }
  m.closed(t.curve.closed);
  m.speed_type(t.speed.type);
  m.speed(t.speed.speed);
  m.mean(t.speed.mean);
  m.amplitude(t.speed.amplitude);
  m.cycles(t.speed.cycles);
  m.phase(t.speed.phase);
  m.speed_s(t.speed.s);
  m.speed_values(t.speed.values);
  FromVec3(t.speed.origin, m.speed_origin());
  FromVec3(t.speed.axis, m.speed_axis());
  m.x_start(t.speed.x_start);
  m.x_end(t.speed.x_end);
  m.correction_gain(t.guidance.correction_gain);
  m.window_length(t.guidance.window_length);
  return m;
}

namespace {
// "" or "trajectory.<field>: expected ..., found <value>" for the first number of `values` that is
// not finite or beyond kMaxTrajectoryValue (finite values near 1e300 overflowed the guidance
// field to Inf/NaN: wire fuzzing, tests/fuzz).
template <typename Values>
std::string CheckRange(const char* field, const Values& values) {
  for (const double v : values) {
    if (!(std::isfinite(v) && std::abs(v) <= kMaxTrajectoryValue)) {
      return std::string("trajectory.") + field + ": expected finite numbers within +-" +
             core::FormatNumber(kMaxTrajectoryValue) + ", found " + core::FormatNumber(v);
    }
  }
  return "";
}
}  // namespace

std::string FromMessage(const teleop_msgs::msg::Trajectory& m, config::TrajectoryConfig& out) {
  const std::pair<const char*, std::vector<double>> numbers[] = {
      {"start", {m.start().begin(), m.start().end()}},
      {"end", {m.end().begin(), m.end().end()}},
      {"centre", {m.centre().begin(), m.centre().end()}},
      {"normal", {m.normal().begin(), m.normal().end()}},
      {"base", {m.base().begin(), m.base().end()}},
      {"axis", {m.axis().begin(), m.axis().end()}},
      {"reference", {m.reference().begin(), m.reference().end()}},
      {"radius", {m.radius()}},
      {"pitch", {m.pitch()}},
      {"turns", {m.turns()}},
      {"speed", {m.speed()}},
      {"mean", {m.mean()}},
      {"amplitude", {m.amplitude()}},
      {"cycles", {m.cycles()}},
      {"phase", {m.phase()}},
      {"speed_origin", {m.speed_origin().begin(), m.speed_origin().end()}},
      {"speed_axis", {m.speed_axis().begin(), m.speed_axis().end()}},
      {"x_start", {m.x_start()}},
      {"x_end", {m.x_end()}},
      {"correction_gain", {m.correction_gain()}},
      {"window_length", {m.window_length()}},
  };
  for (const auto& [field, values] : numbers) {
    if (std::string problem = CheckRange(field, values); !problem.empty()) return problem;
  }
  for (const auto& [field, values] :
       {std::pair<const char*, const std::vector<double>*>{"points", &m.points()},
        {"speed_s", &m.speed_s()},
        {"speed_values", &m.speed_values()}}) {
    if (std::string problem = CheckRange(field, *values); !problem.empty()) return problem;
  }
  if (m.points().size() % 3 != 0) {
    return "trajectory.points: expected x y z triples, found " +
           std::to_string(m.points().size()) + " numbers";
  }
  config::TrajectoryConfig t = out;
  t.curve.type = m.curve_type();
  t.curve.start = ToVec3(m.start());
  t.curve.end = ToVec3(m.end());
  t.curve.centre = ToVec3(m.centre());
  t.curve.normal = ToVec3(m.normal());
  t.curve.base = ToVec3(m.base());
  t.curve.axis = ToVec3(m.axis());
  t.curve.reference = ToVec3(m.reference());
  t.curve.radius = m.radius();
  t.curve.pitch = m.pitch();
  t.curve.turns = m.turns();
  t.curve.points.clear();
  for (std::size_t i = 0; i + 2 < m.points().size(); i += 3) {
    t.curve.points.emplace_back(m.points()[i], m.points()[i + 1], m.points()[i + 2]);
  }
  t.curve.closed = m.closed();
  t.curve.file.clear();
  t.speed.type = m.speed_type();
  t.speed.speed = m.speed();
  t.speed.mean = m.mean();
  t.speed.amplitude = m.amplitude();
  t.speed.cycles = m.cycles();
  t.speed.phase = m.phase();
  t.speed.s = m.speed_s();
  t.speed.values = m.speed_values();
  t.speed.origin = ToVec3(m.speed_origin());
  t.speed.axis = ToVec3(m.speed_axis());
  t.speed.x_start = m.x_start();
  t.speed.x_end = m.x_end();
  t.guidance.correction_gain = m.correction_gain();
  t.guidance.window_length = m.window_length();
  out = std::move(t);
  return "";
}

teleop_msgs::msg::FixtureCommand ToMessage(const core::FixtureSelection& selection,
                                           unsigned long long revision) {
  teleop_msgs::msg::FixtureCommand m;
  m.revision(revision);
  m.fixture(FixtureCode(selection.kind));
  m.speed_guidance(selection.speed_guidance);
  return m;
}

std::string FromMessage(const teleop_msgs::msg::FixtureCommand& m,
                        core::FixtureSelection& selection) {
  core::FixtureSelection s;
  if (!FixtureFromCode(m.fixture(), s.kind)) {
    return "fixture/command: unknown fixture code " + std::to_string(m.fixture());
  }
  s.speed_guidance = m.speed_guidance();
  selection = s;
  return "";
}

namespace {
template <typename Msg>
core::EnergyPacket PacketOf(const Msg& m) noexcept {
  core::EnergyPacket p;
  p.epoch = m.energy_epoch();
  p.ack_epoch = m.energy_ack_epoch();
  p.energy_in = m.energy_in();
  p.energy_out = m.energy_out();
  return p;
}
template <typename Msg>
void SetPacket(const core::EnergyPacket& p, Msg& m) noexcept {
  m.energy_epoch(p.epoch);
  m.energy_ack_epoch(p.ack_epoch);
  m.energy_in(p.energy_in);
  m.energy_out(p.energy_out);
}
}  // namespace

core::EnergyPacket ToEnergyPacket(const teleop_msgs::msg::MasterState& m) noexcept {
  return PacketOf(m);
}
core::EnergyPacket ToEnergyPacket(const teleop_msgs::msg::ForceCommand& m) noexcept {
  return PacketOf(m);
}
void FromEnergyPacket(const core::EnergyPacket& p, teleop_msgs::msg::MasterState& m) noexcept {
  SetPacket(p, m);
}
void FromEnergyPacket(const core::EnergyPacket& p, teleop_msgs::msg::ForceCommand& m) noexcept {
  SetPacket(p, m);
}

}  // namespace teleop::dds

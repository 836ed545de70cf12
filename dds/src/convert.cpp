#include <teleop/dds/convert.hpp>

#include <cmath>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace teleop::dds {

namespace {
std::string Quoted(std::string_view text) { return "'" + std::string(text) + "'"; }
}  // namespace

teleop_msgs::msg::Trajectory ToMessage(const core::TrajectorySpec& t, unsigned long long revision) {
  if (t.curve.kind == core::CurveKind::kRecording || t.speed.kind == core::SpeedKind::kRecording) {
    throw core::ParameterError(
        {"trajectory.curve.type: expected a curve the wire carries (line, circle, helix, "
         "polyline; recording::ResolveRecording converts a recording), found 'recording'"});
  }
  teleop_msgs::msg::Trajectory m;
  m.revision(revision);
  const core::CurveSpec& c = t.curve;
  m.curve_type(std::string(core::ToString(c.kind)));
  FromVec3(c.start, m.start());
  FromVec3(c.end, m.end());
  FromVec3(c.centre, m.centre());
  FromVec3(c.normal, m.normal());
  FromVec3(c.base, m.base());
  FromVec3(c.axis, m.axis());
  FromVec3(c.reference, m.reference());
  m.radius(c.radius);
  m.pitch(c.pitch);
  m.turns(c.turns);
  m.points().reserve(3 * c.points.size());
  for (const core::Vec3& p : c.points) {
    m.points().push_back(p.x());
    m.points().push_back(p.y());
    m.points().push_back(p.z());
  }
  m.closed(c.closed);
  const core::SpeedSpec& v = t.speed;
  m.speed_type(std::string(core::ToString(v.kind)));
  m.speed(v.speed);
  m.mean(v.mean);
  m.amplitude(v.amplitude);
  m.cycles(v.cycles);
  m.phase(v.phase);
  m.speed_s(v.s);
  m.speed_values(v.values);
  FromVec3(v.origin, m.speed_origin());
  FromVec3(v.axis, m.speed_axis());
  m.x_start(v.x_start);
  m.x_end(v.x_end);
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

std::string FromMessage(const teleop_msgs::msg::Trajectory& m, core::TrajectorySpec& out) {
  core::CurveKind curve_kind = core::CurveKind::kCircle;
  if (!core::ParseCurveKind(m.curve_type(), curve_kind) ||
      curve_kind == core::CurveKind::kRecording) {
    return "trajectory.curve_type: expected one of line, circle, helix, polyline, found " +
           Quoted(m.curve_type());
  }
  core::SpeedKind speed_kind = core::SpeedKind::kCosine;
  if (!core::ParseSpeedKind(m.speed_type(), speed_kind) ||
      speed_kind == core::SpeedKind::kRecording) {
    return "trajectory.speed_type: expected one of constant, cosine, sampled, axis_cosine, "
           "found " +
           Quoted(m.speed_type());
  }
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
    return "trajectory.points: expected x y z triples, found " + std::to_string(m.points().size()) +
           " numbers";
  }
  core::TrajectorySpec t = out;
  core::CurveSpec& c = t.curve;
  c = core::CurveSpec{};
  c.kind = curve_kind;
  c.start = ToVec3(m.start());
  c.end = ToVec3(m.end());
  c.centre = ToVec3(m.centre());
  c.normal = ToVec3(m.normal());
  c.base = ToVec3(m.base());
  c.axis = ToVec3(m.axis());
  c.reference = ToVec3(m.reference());
  c.radius = m.radius();
  c.pitch = m.pitch();
  c.turns = m.turns();
  c.points.reserve(m.points().size() / 3);
  for (std::size_t i = 0; i + 2 < m.points().size(); i += 3) {
    c.points.emplace_back(m.points()[i], m.points()[i + 1], m.points()[i + 2]);
  }
  c.closed = m.closed();
  core::SpeedSpec& v = t.speed;
  v = core::SpeedSpec{};
  v.kind = speed_kind;
  v.speed = m.speed();
  v.mean = m.mean();
  v.amplitude = m.amplitude();
  v.cycles = m.cycles();
  v.phase = m.phase();
  v.s = m.speed_s();
  v.values = m.speed_values();
  v.origin = ToVec3(m.speed_origin());
  v.axis = ToVec3(m.speed_axis());
  v.x_start = m.x_start();
  v.x_end = m.x_end();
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

core::EnergyPacket ToEnergyPacket(const teleop_msgs::msg::SlaveState& m) noexcept {
  return PacketOf(m);
}
void FromEnergyPacket(const core::EnergyPacket& p, teleop_msgs::msg::SlaveState& m) noexcept {
  SetPacket(p, m);
}

void ToSlaveChannelPacket(const teleop_msgs::msg::ProxyState& m, core::EnergyPacket& packet,
                          std::uint32_t& slave_id, std::uint32_t& source_id) noexcept {
  packet.epoch = m.slave_energy_epoch();
  packet.ack_epoch = m.slave_energy_ack_epoch();
  packet.energy_in = m.slave_energy_in();
  packet.energy_out = m.slave_energy_out();
  slave_id = m.energy_slave_id();
  source_id = m.energy_slave_source_id();
}

void FromSlaveEnergyReport(const core::SlaveEnergyReport& r,
                           teleop_msgs::msg::ProxyState& m) noexcept {
  m.energy_slave_id(r.slave_id);
  m.energy_slave_source_id(r.source_id);
  m.slave_energy_epoch(r.packet.epoch);
  m.slave_energy_ack_epoch(r.packet.ack_epoch);
  m.slave_energy_in(r.packet.energy_in);
  m.slave_energy_out(r.packet.energy_out);
  m.slave_passivity_budget(r.budget);
  m.slave_passivity_damping(r.damping);
  m.slave_passivity_active(r.active);
  m.slave_passivity_dissipated(r.dissipated);
  m.slave_passivity_active_share(r.active_share);
}

core::ProxyMasterSample ToProxyMasterSample(const teleop_msgs::msg::MasterState& m,
                                            std::int64_t arrival_ns) noexcept {
  core::ProxyMasterSample s;
  s.position = ToVec3(m.position());
  s.velocity = ToVec3(m.velocity());
  s.seq = m.seq();
  s.stamp_ns = m.stamp_ns();
  s.source_id = m.source_id();
  s.buttons = m.buttons();
  s.arrival_ns = arrival_ns;
  s.energy = ToEnergyPacket(m);
  s.clock_source = m.clock_source_id();
  s.clock = ToClockEstimate(m.clock_source_id(), m.clock_offset_ns(), m.clock_delay_ns(),
                            m.clock_uncertainty_ns());
  return s;
}

core::MasterCommand ToMasterCommand(const teleop_msgs::msg::ForceCommand& cmd,
                                    std::int64_t arrival_ns) noexcept {
  core::MasterCommand c;
  c.force = ToVec3(cmd.force());
  c.seq = cmd.seq();
  c.stamp_ns = cmd.stamp_ns();
  c.source_id = cmd.source_id();
  c.arrival_ns = arrival_ns;
  c.answers_seq = cmd.master_seq();
  c.answers_stamp_ns = cmd.master_stamp_ns();
  c.answers_receive_ns = cmd.master_receive_ns();
  return c;
}

core::ProxySample ToProxySample(const teleop_msgs::msg::ProxyState& msg,
                                std::int64_t arrival_ns) noexcept {
  core::ProxySample s;
  s.position = ToVec3(msg.position());
  s.seq = msg.seq();
  s.stamp_ns = msg.stamp_ns();
  s.source_id = msg.source_id();
  s.tracking = msg.status() == static_cast<std::uint8_t>(ProxyStatus::kTracking);
  s.clutch = (msg.master_buttons() & kClutchButton) != 0;
  s.arrival_ns = arrival_ns;
  s.clock_slave_id = msg.clock_slave_id();
  s.clock_source = msg.clock_slave_source_id();
  s.clock = ToClockEstimate(msg.clock_slave_source_id(), msg.clock_offset_ns(),
                            msg.clock_delay_ns(), msg.clock_uncertainty_ns());
  // The proxy's energy packet of one slave channel (slaves in turn); the supervisor takes its own.
  ToSlaveChannelPacket(msg, s.energy, s.energy_slave_id, s.energy_source);
  return s;
}

core::ScaleCommand ToScaleCommand(const teleop_msgs::msg::SlaveCommand& msg) noexcept {
  core::ScaleCommand c;
  c.revision = msg.revision();
  c.slave_id = msg.slave_id();
  c.scale = ToVec3(msg.scale());
  return c;
}

core::ProxySlaveSample ToProxySlaveSample(const teleop_msgs::msg::SlaveState& msg,
                                          std::int64_t arrival_ns) noexcept {
  core::ProxySlaveSample s;
  s.slave_id = msg.slave_id();
  s.source_id = msg.source_id();
  s.force_on_proxy = ToVec3(msg.force_on_proxy());
  s.arrival_ns = arrival_ns;
  s.stamp_ns = msg.stamp_ns();
  s.proxy_stamp_ns = msg.proxy_stamp_ns();
  s.proxy_receive_ns = msg.proxy_receive_ns();
  s.proxy_source_id = msg.proxy_source_id();
  s.energy = ToEnergyPacket(msg);
  return s;
}

core::ClockEstimate ToClockEstimate(std::uint32_t about, long long offset_ns, long long delay_ns,
                                    long long uncertainty_ns) noexcept {
  core::ClockEstimate e;
  if (about == 0 || uncertainty_ns < 0) return e;
  e.valid = true;
  e.offset_ns = offset_ns;
  e.delay_ns = delay_ns;
  e.uncertainty_ns = uncertainty_ns;
  return e;
}

void FromClockEstimate(const core::MasterSafetyOutput& out,
                       teleop_msgs::msg::MasterState& msg) noexcept {
  msg.clock_source_id(out.clock.valid ? out.clock_source : 0u);
  msg.clock_offset_ns(out.clock.offset_ns);
  msg.clock_delay_ns(out.clock.delay_ns);
  msg.clock_uncertainty_ns(WireUncertainty(out.clock));
}

void FromClockEstimate(const core::SlaveClockReport& r,
                       teleop_msgs::msg::ProxyState& msg) noexcept {
  msg.clock_slave_id(r.clock.valid ? r.slave_id : 0u);
  msg.clock_slave_source_id(r.clock.valid ? r.source_id : 0u);
  msg.clock_offset_ns(r.clock.offset_ns);
  msg.clock_delay_ns(r.clock.delay_ns);
  msg.clock_uncertainty_ns(WireUncertainty(r.clock));
}

void FromClockEstimate(const core::SlaveSupervisorOutput& out,
                       teleop_msgs::msg::SlaveState& msg) noexcept {
  msg.proxy_stamp_ns(out.proxy_stamp_ns);
  msg.proxy_receive_ns(out.proxy_receive_ns);
  msg.clock_offset_ns(out.clock.offset_ns);
  msg.clock_delay_ns(out.clock.delay_ns);
  msg.clock_uncertainty_ns(WireUncertainty(out.clock));
}

}  // namespace teleop::dds

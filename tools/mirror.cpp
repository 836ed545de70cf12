#include "mirror.hpp"

namespace teleop::tools::mirror {

namespace {

Mirrored Make(const std::array<double, 3>& p, const std::array<double, 3>& v,
              const std::array<double, 3>& f, const std::string& frame_id, std::int64_t stamp_ns) {
  Mirrored out;
  std_msgs::msg::dds_::Header_ header;
  header.stamp(TimeOf(stamp_ns));
  header.frame_id(frame_id);
  out.pose.header(header);
  out.pose.pose().position().x(p[0]);
  out.pose.pose().position().y(p[1]);
  out.pose.pose().position().z(p[2]);
  out.pose.pose().orientation().w(1.0);
  out.twist.header(header);
  out.twist.twist().linear().x(v[0]);
  out.twist.twist().linear().y(v[1]);
  out.twist.twist().linear().z(v[2]);
  out.wrench.header(header);
  out.wrench.wrench().force().x(f[0]);
  out.wrench.wrench().force().y(f[1]);
  out.wrench.wrench().force().z(f[2]);
  return out;
}

}  // namespace

builtin_interfaces::msg::dds_::Time_ TimeOf(std::int64_t ns) {
  std::int64_t sec = ns / 1'000'000'000;
  std::int64_t rest = ns % 1'000'000'000;
  if (rest < 0) {
    rest += 1'000'000'000;
    --sec;
  }
  builtin_interfaces::msg::dds_::Time_ t;
  t.sec(static_cast<std::int32_t>(sec));
  t.nanosec(static_cast<std::uint32_t>(rest));
  return t;
}

std::string MirrorTopic(const std::string& name_space, const std::string& part,
                        const std::string& kind) {
  return "rt/" + (name_space.empty() ? std::string() : name_space + "/") + "teleop/" + part + "/" +
         kind;
}

Mirrored FromMaster(const teleop_msgs::msg::MasterState& m, const std::string& frame_id,
                    std::int64_t stamp_ns) {
  return Make(m.position(), m.velocity(), m.applied_force(), frame_id, stamp_ns);
}

Mirrored FromProxy(const teleop_msgs::msg::ProxyState& m, const std::string& frame_id,
                   std::int64_t stamp_ns) {
  return Make(m.position(), m.velocity(), m.force_on_master(), frame_id, stamp_ns);
}

Mirrored FromSlave(const teleop_msgs::msg::SlaveState& m, const std::string& frame_id,
                   std::int64_t stamp_ns) {
  return Make(m.position(), m.velocity(), m.contact_force(), frame_id, stamp_ns);
}

}  // namespace teleop::tools::mirror

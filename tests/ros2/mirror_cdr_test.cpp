// The standard ROS 2 types of the mirrors (idl/ros2/StandardMsgs.idl, docs/ros2.md): their DDS
// type names as rosidl generates them, golden XCDR1 bytes of PoseStamped, TwistStamped and
// WrenchStamped built by hand from the rules (encapsulation 00 01 00 00; int32 sec, uint32
// nanosec; frame_id as uint32 length with the NUL, bytes, NUL; doubles aligned to 8 counted
// after the header), and what each of our states becomes (tools/mirror.cpp).
#include "../../tools/mirror.hpp"

#include <StandardMsgsPubSubTypes.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace teleop::ros2 {
namespace {

using namespace geometry_msgs::msg::dds_;

/// XCDR1 little endian by hand: each primitive aligned to its size from the start of the body.
class Bytes {
 public:
  Bytes() : data_{0x00, 0x01, 0x00, 0x00} {}
  template <typename T>
  Bytes& Put(T value) {
    while ((data_.size() - 4) % sizeof(T) != 0) data_.push_back(0);
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    data_.insert(data_.end(), raw, raw + sizeof(T));
    return *this;
  }
  Bytes& String(const std::string& s) {
    Put(static_cast<std::uint32_t>(s.size() + 1));
    data_.insert(data_.end(), s.begin(), s.end());
    data_.push_back(0);
    return *this;
  }
  Bytes& Header(std::int32_t sec, std::uint32_t nanosec, const std::string& frame) {
    return Put(sec).Put(nanosec).String(frame);
  }
  Bytes& Vec(double x, double y, double z) { return Put(x).Put(y).Put(z); }
  const std::vector<unsigned char>& data() const { return data_; }

 private:
  std::vector<unsigned char> data_;
};

template <typename PubSubType, typename Msg>
std::vector<unsigned char> Serialise(Msg& msg) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&msg)());
  EXPECT_TRUE(type.serialize(&msg, &payload));
  return {payload.data, payload.data + payload.length};
}

std::string Hex(const std::vector<unsigned char>& b) {
  std::string s;
  char two[4];
  for (std::size_t i = 0; i < b.size(); ++i) {
    std::snprintf(two, sizeof(two), "%02x%s", b[i], (i + 1) % 16 == 0 ? "\n" : " ");
    s += two;
  }
  return s;
}

TEST(MirrorTypes, DdsTypeNamesAreRos2s) {
  EXPECT_STREQ(PoseStamped_PubSubType().getName(), "geometry_msgs::msg::dds_::PoseStamped_");
  EXPECT_STREQ(TwistStamped_PubSubType().getName(), "geometry_msgs::msg::dds_::TwistStamped_");
  EXPECT_STREQ(WrenchStamped_PubSubType().getName(), "geometry_msgs::msg::dds_::WrenchStamped_");
  EXPECT_STREQ(std_msgs::msg::dds_::Header_PubSubType().getName(), "std_msgs::msg::dds_::Header_");
  EXPECT_STREQ(builtin_interfaces::msg::dds_::Time_PubSubType().getName(),
               "builtin_interfaces::msg::dds_::Time_");
}

teleop_msgs::msg::MasterState Master() {
  teleop_msgs::msg::MasterState m;
  m.position({0.125, -0.25, 0.375});
  m.velocity({1.5, -2.5, 3.5});
  m.applied_force({-0.5, 0.75, -1.25});
  m.hand_force({9.0, 9.0, 9.0});  // Not mirrored.
  return m;
}
// 2026-12-16T15:10:04.000000123Z (a stamp whose nanoseconds are not zero).
constexpr std::int64_t kStampNs = 1'797'433'404'000'000'123LL;

TEST(MirrorTypes, PoseStampedGoldenBytes) {
  tools::mirror::Mirrored m = tools::mirror::FromMaster(Master(), "world", kStampNs);
  const std::vector<unsigned char> expected = Bytes()
                                                  .Header(1'797'433'404, 123, "world")
                                                  .Vec(0.125, -0.25, 0.375)  // position
                                                  .Put(0.0)
                                                  .Put(0.0)
                                                  .Put(0.0)  // x, y, z
                                                  .Put(1.0)  // w
                                                  .data();
  // "world": 12 + 6 bytes, 6 of padding to the doubles at 24: 4 + 24 + 56 = 84 bytes.
  ASSERT_EQ(expected.size(), 84u);
  const auto got = Serialise<PoseStamped_PubSubType>(m.pose);
  EXPECT_EQ(got, expected) << "got\n" << Hex(got) << "\nexpected\n" << Hex(expected);
}

TEST(MirrorTypes, TwistStampedGoldenBytes) {
  tools::mirror::Mirrored m = tools::mirror::FromMaster(Master(), "map", kStampNs);
  // "map": 12 + 4 = 16, the doubles follow without padding: 4 + 16 + 48 = 68 bytes.
  const std::vector<unsigned char> expected = Bytes()
                                                  .Header(1'797'433'404, 123, "map")
                                                  .Vec(1.5, -2.5, 3.5)  // linear
                                                  .Vec(0.0, 0.0, 0.0)   // angular
                                                  .data();
  ASSERT_EQ(expected.size(), 68u);
  const auto got = Serialise<TwistStamped_PubSubType>(m.twist);
  EXPECT_EQ(got, expected) << "got\n" << Hex(got) << "\nexpected\n" << Hex(expected);
}

TEST(MirrorTypes, WrenchStampedGoldenBytes) {
  tools::mirror::Mirrored m = tools::mirror::FromMaster(Master(), "tool_base", kStampNs);
  // "tool_base": 12 + 10 = 22, padded to 24: 4 + 24 + 48 = 76 bytes.
  const std::vector<unsigned char> expected = Bytes()
                                                  .Header(1'797'433'404, 123, "tool_base")
                                                  .Vec(-0.5, 0.75, -1.25)  // force
                                                  .Vec(0.0, 0.0, 0.0)      // torque
                                                  .data();
  ASSERT_EQ(expected.size(), 76u);
  const auto got = Serialise<WrenchStamped_PubSubType>(m.wrench);
  EXPECT_EQ(got, expected) << "got\n" << Hex(got) << "\nexpected\n" << Hex(expected);
}

TEST(Mirror, ProxyAndSlaveMirrorTheirOwnForcesAndTopicsFollowRos2Names) {
  teleop_msgs::msg::ProxyState p;
  p.position({0.1, 0.2, 0.3});
  p.force_on_master({1.0, 2.0, 3.0});
  p.slave_force({7.0, 7.0, 7.0});
  const auto mp = tools::mirror::FromProxy(p, "world", 0);
  EXPECT_EQ(mp.pose.pose().position().y(), 0.2);
  EXPECT_EQ(mp.wrench.wrench().force().z(), 3.0);
  teleop_msgs::msg::SlaveState s;
  s.velocity({-1.0, 0.0, 1.0});
  s.contact_force({0.0, -4.0, 0.0});
  s.coupling_force({8.0, 8.0, 8.0});
  const auto ms = tools::mirror::FromSlave(s, "world", 0);
  EXPECT_EQ(ms.twist.twist().linear().x(), -1.0);
  EXPECT_EQ(ms.wrench.wrench().force().y(), -4.0);
  EXPECT_EQ(tools::mirror::MirrorTopic("", "master", "pose"), "rt/teleop/master/pose");
  EXPECT_EQ(tools::mirror::MirrorTopic("lab/a", "slave_2", "wrench"),
            "rt/lab/a/teleop/slave_2/wrench");
}

TEST(Mirror, TimeOfSplitsNanosecondsWithNanosecInRange) {
  const auto t = tools::mirror::TimeOf(-1'500'000'000LL);
  EXPECT_EQ(t.sec(), -2);
  EXPECT_EQ(t.nanosec(), 500'000'000u);
  const auto u = tools::mirror::TimeOf(kStampNs);
  EXPECT_EQ(u.sec(), 1'797'433'404);
  EXPECT_EQ(u.nanosec(), 123u);
}

}  // namespace
}  // namespace teleop::ros2

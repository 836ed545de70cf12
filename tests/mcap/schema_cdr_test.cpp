// The ros2msg schemas written into recordings describe the bytes Fast DDS sends: for every
// project type, CDR bytes built from the schema alone (XCDR1 alignment, docs/recording.md)
// deserialise with the fastddsgen type support and serialise back to the same bytes.
#include <teleop/dds/topics.hpp>
#include <teleop/mcap/ros2msg.hpp>

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

namespace teleop::mcap {
namespace {

/// Plain CDR little endian after the `00 01 00 00` header; alignment counted from the body.
class CdrBuilder {
 public:
  CdrBuilder() : bytes_{0x00, 0x01, 0x00, 0x00} {}
  void Primitive(const std::string& type, std::uint64_t value) {
    const std::size_t size = Size(type);
    Align(size);
    if (type == "float64") {
      double d = static_cast<double>(value) + 0.5;
      Raw(&d, 8);
    } else if (type == "float32") {
      float f = static_cast<float>(value) + 0.5f;
      Raw(&f, 4);
    } else if (type == "bool") {
      bytes_.push_back(static_cast<std::uint8_t>(value & 1));
    } else {
      for (std::size_t i = 0; i < size; ++i)
        bytes_.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
    }
  }
  void String(const std::string& s) {
    Primitive("uint32", s.size() + 1);
    Raw(s.c_str(), s.size() + 1);
  }
  static std::size_t Size(const std::string& type) {
    if (type == "float64" || type == "int64" || type == "uint64") return 8;
    if (type == "float32" || type == "int32" || type == "uint32") return 4;
    if (type == "int16" || type == "uint16") return 2;
    if (type == "bool" || type == "uint8" || type == "int8" || type == "char") return 1;
    ADD_FAILURE() << "no CDR size for " << type;
    return 1;
  }
  std::vector<std::uint8_t>& bytes() { return bytes_; }

 private:
  void Align(std::size_t n) {
    while ((bytes_.size() - 4) % n != 0) bytes_.push_back(0);
  }
  void Raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    bytes_.insert(bytes_.end(), b, b + n);
  }
  std::vector<std::uint8_t> bytes_;
};

void Build(CdrBuilder& cdr, const MsgStruct& s, std::uint64_t& counter) {
  for (const MsgField& f : s.fields) {
    ASSERT_TRUE(f.dependency.empty()) << "nested structs: extend this test";
    std::size_t count = 1;
    if (f.array == "[]" || f.array.rfind("[<=", 0) == 0) {
      count = 2;
      cdr.Primitive("uint32", count);
    } else if (!f.array.empty()) {
      count = std::stoul(f.array.substr(1));
    }
    for (std::size_t i = 0; i < count; ++i) {
      if (f.type.rfind("string", 0) == 0) {
        cdr.String("s" + std::to_string(++counter));
      } else {
        // Small values: every enum-like octet and every bool stays valid.
        cdr.Primitive(f.type, f.type == "bool" ? (counter++ & 1) : (++counter % 3));
      }
    }
  }
}

template <typename PubSubType, typename Msg>
void CheckType(const std::string& name) {
  const MsgStruct* s = nullptr;
  for (const MsgStruct& candidate : ProjectStructs()) {
    if (candidate.full_name == "teleop_msgs/msg/" + name) s = &candidate;
  }
  ASSERT_NE(s, nullptr) << name;
  CdrBuilder cdr;
  std::uint64_t counter = 0;
  Build(cdr, *s, counter);
  std::vector<std::uint8_t>& bytes = cdr.bytes();
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t in(static_cast<std::uint32_t>(bytes.size() + 64));
  std::memcpy(in.data, bytes.data(), bytes.size());
  in.length = static_cast<std::uint32_t>(bytes.size());
  Msg msg;
  ASSERT_TRUE(type.deserialize(&in, &msg)) << name;
  eprosima::fastrtps::rtps::SerializedPayload_t out(
      static_cast<std::uint32_t>(type.getSerializedSizeProvider(&msg)()));
  ASSERT_TRUE(type.serialize(&msg, &out)) << name;
  ASSERT_EQ(out.length, bytes.size()) << name << ": the schema and the type differ in size";
  EXPECT_EQ(std::vector<std::uint8_t>(out.data, out.data + out.length), bytes) << name;
}

TEST(SchemaCdr, EverySchemaDescribesTheWireBytesOfItsType) {
  using namespace teleop_msgs::msg;
  CheckType<MasterStatePubSubType, MasterState>("MasterState");
  CheckType<ForceCommandPubSubType, ForceCommand>("ForceCommand");
  CheckType<ProxyStatePubSubType, ProxyState>("ProxyState");
  CheckType<SlaveStatePubSubType, SlaveState>("SlaveState");
  CheckType<FixtureCommandPubSubType, FixtureCommand>("FixtureCommand");
  CheckType<TrajectoryPubSubType, Trajectory>("Trajectory");
  CheckType<SlaveCommandPubSubType, SlaveCommand>("SlaveCommand");
}

}  // namespace
}  // namespace teleop::mcap

// Golden bytes of every message type: a fixed sample serialised by the fastddsgen type support
// (what the nodes send) equals the bytes built by hand from the XCDR1 rules (docs/ros2.md): the
// encapsulation header 00 01 00 00 (plain CDR, little endian), each primitive aligned to its own
// size counted from the byte after the header, T[N] inline, strings and sequences a uint32
// length first (strings: bytes and NUL). The layout is pinned by the tables below (ros2msg
// spelling, the IDL's order): fields appended to a struct are built from the IDL (zero, empty)
// and pass; any change of a pinned field's type, order or name fails until its table is updated
// on purpose, because it breaks every reader built from the old layout (ROS 2, recordings).
#include <teleop_msgs/msg/FixtureCommandPubSubTypes.h>
#include <teleop_msgs/msg/ForceCommandPubSubTypes.h>
#include <teleop_msgs/msg/MasterStatePubSubTypes.h>
#include <teleop_msgs/msg/ProxyStatePubSubTypes.h>
#include <teleop_msgs/msg/SlaveCommandPubSubTypes.h>
#include <teleop_msgs/msg/SlaveStatePubSubTypes.h>
#include <teleop_msgs/msg/TrajectoryPubSubTypes.h>
#include <teleop/mcap/ros2msg.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace teleop::ros2 {
namespace {

/// The values a sample was given, by field name (integers as their two's complement bits).
struct Sample {
  std::map<std::string, std::vector<std::uint64_t>> integers;
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::string> strings;
};

#define INTEGER(field, value) \
  msg.field(value);           \
  sample.integers[#field] = {static_cast<std::uint64_t>(value)}
#define REAL(field, value) \
  msg.field(value);        \
  sample.reals[#field] = {value}
#define ARRAY3(field, a, b, c) \
  msg.field({a, b, c});        \
  sample.reals[#field] = {a, b, c}
#define SEQUENCE(field, ...)                   \
  msg.field(std::vector<double>{__VA_ARGS__}); \
  sample.reals[#field] = {__VA_ARGS__}
#define STRING(field, value) \
  msg.field(value);          \
  sample.strings[#field] = value

// MasterState: the layout pinned, and a sample giving every pinned field a distinct value.
const char* const kMasterStateLayout =
    "uint64 seq; int64 stamp_ns; uint32 source_id; float64[3] position; float64[3] velocity;"
    "float64[3] applied_force; float64[3] hand_force; uint8 status; uint32 buttons;"
    "bool force_saturated; uint64 last_command_seq; int64 round_trip_ns;"
    "uint32 commands_accepted; uint32 rejected_non_finite; uint32 rejected_out_of_order;"
    "uint32 rejected_stale; uint32 rejected_foreign; uint32 watchdog_trips;"
    "uint32 command_source_id; uint32 candidate_source_id; bool adopting; bool resuming;"
    "uint32 rejected_seq_jump; uint32 source_adoptions; uint32 adoption_aborts;"
    "uint32 commands_superseded; uint32 device_errors; uint32 energy_epoch;"
    "uint32 energy_ack_epoch; float64 energy_in; float64 energy_out; float64 energy_reserve;"
    "float64 passivity_budget; float64 passivity_damping; float64 passivity_force_cut;"
    "bool passivity_active; float64 passivity_dissipated; float64 passivity_dissipation_rate;"
    "float64 passivity_active_duty; bool passivity_alarm; uint32 passivity_alarms;"
    "uint32 energy_epochs; uint32 energy_rejected_invalid; uint32 energy_rejected_decreasing;";
void Fill(teleop_msgs::msg::MasterState& msg, Sample& sample) {
  INTEGER(seq, 0x1122334455667700ULL + 1);
  INTEGER(stamp_ns, -1000000007LL * 2);
  INTEGER(source_id, 0xA1B2C300u + 3);
  ARRAY3(position, 4.125, 4.25, -4.375);
  ARRAY3(velocity, 5.125, 5.25, -5.375);
  ARRAY3(applied_force, 6.125, 6.25, -6.375);
  ARRAY3(hand_force, 7.125, 7.25, -7.375);
  INTEGER(status, std::uint8_t{8});
  INTEGER(buttons, 0xA1B2C300u + 9);
  INTEGER(force_saturated, true);
  INTEGER(last_command_seq, 0x1122334455667700ULL + 11);
  INTEGER(round_trip_ns, -1000000007LL * 12);
  INTEGER(commands_accepted, 0xA1B2C300u + 13);
  INTEGER(rejected_non_finite, 0xA1B2C300u + 14);
  INTEGER(rejected_out_of_order, 0xA1B2C300u + 15);
  INTEGER(rejected_stale, 0xA1B2C300u + 16);
  INTEGER(rejected_foreign, 0xA1B2C300u + 17);
  INTEGER(watchdog_trips, 0xA1B2C300u + 18);
  INTEGER(command_source_id, 0xA1B2C300u + 19);
  INTEGER(candidate_source_id, 0xA1B2C300u + 20);
  INTEGER(adopting, true);
  INTEGER(resuming, true);
  INTEGER(rejected_seq_jump, 0xA1B2C300u + 23);
  INTEGER(source_adoptions, 0xA1B2C300u + 24);
  INTEGER(adoption_aborts, 0xA1B2C300u + 25);
  INTEGER(commands_superseded, 0xA1B2C300u + 26);
  INTEGER(device_errors, 0xA1B2C300u + 27);
  INTEGER(energy_epoch, 0xA1B2C300u + 28);
  INTEGER(energy_ack_epoch, 0xA1B2C300u + 29);
  REAL(energy_in, 30.125);
  REAL(energy_out, 31.125);
  REAL(energy_reserve, 32.125);
  REAL(passivity_budget, 33.125);
  REAL(passivity_damping, 34.125);
  REAL(passivity_force_cut, 35.125);
  INTEGER(passivity_active, true);
  REAL(passivity_dissipated, 37.125);
  REAL(passivity_dissipation_rate, 38.125);
  REAL(passivity_active_duty, 39.125);
  INTEGER(passivity_alarm, true);
  INTEGER(passivity_alarms, 0xA1B2C300u + 41);
  INTEGER(energy_epochs, 0xA1B2C300u + 42);
  INTEGER(energy_rejected_invalid, 0xA1B2C300u + 43);
  INTEGER(energy_rejected_decreasing, 0xA1B2C300u + 44);
}

// ForceCommand: the layout pinned, and a sample giving every pinned field a distinct value.
const char* const kForceCommandLayout =
    "uint64 seq; int64 stamp_ns; uint32 source_id; uint64 master_seq; int64 master_stamp_ns;"
    "float64[3] force; uint32 energy_epoch; uint32 energy_ack_epoch; float64 energy_in;"
    "float64 energy_out;";
void Fill(teleop_msgs::msg::ForceCommand& msg, Sample& sample) {
  INTEGER(seq, 0x1122334455667700ULL + 1);
  INTEGER(stamp_ns, -1000000007LL * 2);
  INTEGER(source_id, 0xA1B2C300u + 3);
  INTEGER(master_seq, 0x1122334455667700ULL + 4);
  INTEGER(master_stamp_ns, -1000000007LL * 5);
  ARRAY3(force, 6.125, 6.25, -6.375);
  INTEGER(energy_epoch, 0xA1B2C300u + 7);
  INTEGER(energy_ack_epoch, 0xA1B2C300u + 8);
  REAL(energy_in, 9.125);
  REAL(energy_out, 10.125);
}

// ProxyState: the layout pinned, and a sample giving every pinned field a distinct value.
const char* const kProxyStateLayout =
    "uint64 seq; int64 stamp_ns; uint32 source_id; uint64 master_seq; float64[3] position;"
    "float64[3] velocity; float64 s; float64[3] delta_d; float64 v_d; float64 k_s;"
    "float64[3] force_on_master; uint8 fixture; bool speed_guidance; uint8 status;"
    "uint64 trajectory_revision; uint64 fixture_revision; uint32 master_resets;"
    "uint32 master_buttons; float64[3] slave_force; uint8 slaves_active; uint8 slaves_lost;"
    "uint32 slave_losses; uint32 slaves_rejected; uint32 master_source; bool second_master;"
    "uint32 second_master_source; uint32 master_foreign; uint32 master_non_finite;"
    "uint32 master_duplicates; uint32 master_backlog_dropped; uint32 master_losses;"
    "uint32 slave_samples_dropped; uint32 energy_epoch; float64 energy_in; float64 energy_out;"
    "float64 passivity_budget; float64 passivity_kept; bool passivity_active;"
    "float64 passivity_drift; float64 passivity_active_duty; float64 passivity_dissipation_rate;"
    "bool passivity_alarm; uint32 passivity_alarms; uint32 energy_epochs;"
    "uint32 energy_rejected_invalid; uint32 energy_rejected_decreasing;";
void Fill(teleop_msgs::msg::ProxyState& msg, Sample& sample) {
  INTEGER(seq, 0x1122334455667700ULL + 1);
  INTEGER(stamp_ns, -1000000007LL * 2);
  INTEGER(source_id, 0xA1B2C300u + 3);
  INTEGER(master_seq, 0x1122334455667700ULL + 4);
  ARRAY3(position, 5.125, 5.25, -5.375);
  ARRAY3(velocity, 6.125, 6.25, -6.375);
  REAL(s, 7.125);
  ARRAY3(delta_d, 8.125, 8.25, -8.375);
  REAL(v_d, 9.125);
  REAL(k_s, 10.125);
  ARRAY3(force_on_master, 11.125, 11.25, -11.375);
  INTEGER(fixture, std::uint8_t{12});
  INTEGER(speed_guidance, true);
  INTEGER(status, std::uint8_t{14});
  INTEGER(trajectory_revision, 0x1122334455667700ULL + 15);
  INTEGER(fixture_revision, 0x1122334455667700ULL + 16);
  INTEGER(master_resets, 0xA1B2C300u + 17);
  INTEGER(master_buttons, 0xA1B2C300u + 18);
  ARRAY3(slave_force, 19.125, 19.25, -19.375);
  INTEGER(slaves_active, std::uint8_t{20});
  INTEGER(slaves_lost, std::uint8_t{21});
  INTEGER(slave_losses, 0xA1B2C300u + 22);
  INTEGER(slaves_rejected, 0xA1B2C300u + 23);
  INTEGER(master_source, 0xA1B2C300u + 24);
  INTEGER(second_master, true);
  INTEGER(second_master_source, 0xA1B2C300u + 26);
  INTEGER(master_foreign, 0xA1B2C300u + 27);
  INTEGER(master_non_finite, 0xA1B2C300u + 28);
  INTEGER(master_duplicates, 0xA1B2C300u + 29);
  INTEGER(master_backlog_dropped, 0xA1B2C300u + 30);
  INTEGER(master_losses, 0xA1B2C300u + 31);
  INTEGER(slave_samples_dropped, 0xA1B2C300u + 32);
  INTEGER(energy_epoch, 0xA1B2C300u + 33);
  REAL(energy_in, 34.125);
  REAL(energy_out, 35.125);
  REAL(passivity_budget, 36.125);
  REAL(passivity_kept, 37.125);
  INTEGER(passivity_active, true);
  REAL(passivity_drift, 39.125);
  REAL(passivity_active_duty, 40.125);
  REAL(passivity_dissipation_rate, 41.125);
  INTEGER(passivity_alarm, true);
  INTEGER(passivity_alarms, 0xA1B2C300u + 43);
  INTEGER(energy_epochs, 0xA1B2C300u + 44);
  INTEGER(energy_rejected_invalid, 0xA1B2C300u + 45);
  INTEGER(energy_rejected_decreasing, 0xA1B2C300u + 46);
}

// SlaveState: the layout pinned, and a sample giving every pinned field a distinct value.
const char* const kSlaveStateLayout =
    "uint64 seq; int64 stamp_ns; uint32 source_id; uint32 slave_id; uint64 proxy_seq;"
    "float64[3] position; float64[3] velocity; float64[3] contact_force; float64[3] target;"
    "float64[3] coupling_force; float64[3] force_on_proxy; float64[3] scale; uint8 status;"
    "uint8 flags; uint32 proxy_source_id; uint64 proxy_foreign; uint64 proxy_out_of_order;";
void Fill(teleop_msgs::msg::SlaveState& msg, Sample& sample) {
  INTEGER(seq, 0x1122334455667700ULL + 1);
  INTEGER(stamp_ns, -1000000007LL * 2);
  INTEGER(source_id, 0xA1B2C300u + 3);
  INTEGER(slave_id, 0xA1B2C300u + 4);
  INTEGER(proxy_seq, 0x1122334455667700ULL + 5);
  ARRAY3(position, 6.125, 6.25, -6.375);
  ARRAY3(velocity, 7.125, 7.25, -7.375);
  ARRAY3(contact_force, 8.125, 8.25, -8.375);
  ARRAY3(target, 9.125, 9.25, -9.375);
  ARRAY3(coupling_force, 10.125, 10.25, -10.375);
  ARRAY3(force_on_proxy, 11.125, 11.25, -11.375);
  ARRAY3(scale, 12.125, 12.25, -12.375);
  INTEGER(status, std::uint8_t{13});
  INTEGER(flags, std::uint8_t{14});
  INTEGER(proxy_source_id, 0xA1B2C300u + 15);
  INTEGER(proxy_foreign, 0x1122334455667700ULL + 16);
  INTEGER(proxy_out_of_order, 0x1122334455667700ULL + 17);
}

// FixtureCommand: the layout pinned, and a sample giving every pinned field a distinct value.
const char* const kFixtureCommandLayout =
    "uint64 revision; int64 stamp_ns; uint8 fixture; bool speed_guidance;";
void Fill(teleop_msgs::msg::FixtureCommand& msg, Sample& sample) {
  INTEGER(revision, 0x1122334455667700ULL + 1);
  INTEGER(stamp_ns, -1000000007LL * 2);
  INTEGER(fixture, std::uint8_t{3});
  INTEGER(speed_guidance, true);
}

// Trajectory: the layout pinned, and a sample giving every pinned field a distinct value.
const char* const kTrajectoryLayout =
    "uint64 revision; int64 stamp_ns; string curve_type; float64[3] start; float64[3] end;"
    "float64[3] centre; float64[3] normal; float64[3] base; float64[3] axis;"
    "float64[3] reference; float64 radius; float64 pitch; float64 turns; float64[] points;"
    "bool closed; string speed_type; float64 speed; float64 mean; float64 amplitude;"
    "float64 cycles; float64 phase; float64[] speed_s; float64[] speed_values;"
    "float64[3] speed_origin; float64[3] speed_axis; float64 x_start; float64 x_end;"
    "float64 correction_gain; float64 window_length;";
void Fill(teleop_msgs::msg::Trajectory& msg, Sample& sample) {
  INTEGER(revision, 0x1122334455667700ULL + 1);
  INTEGER(stamp_ns, -1000000007LL * 2);
  STRING(curve_type, "helix");
  ARRAY3(start, 4.125, 4.25, -4.375);
  ARRAY3(end, 5.125, 5.25, -5.375);
  ARRAY3(centre, 6.125, 6.25, -6.375);
  ARRAY3(normal, 7.125, 7.25, -7.375);
  ARRAY3(base, 8.125, 8.25, -8.375);
  ARRAY3(axis, 9.125, 9.25, -9.375);
  ARRAY3(reference, 10.125, 10.25, -10.375);
  REAL(radius, 11.125);
  REAL(pitch, 12.125);
  REAL(turns, 13.125);
  SEQUENCE(points, 14.5, -14.75, 14.0625);
  INTEGER(closed, true);
  STRING(speed_type, "cosine");
  REAL(speed, 17.125);
  REAL(mean, 18.125);
  REAL(amplitude, 19.125);
  REAL(cycles, 20.125);
  REAL(phase, 21.125);
  SEQUENCE(speed_s, 22.5, -22.75);
  SEQUENCE(speed_values, 23.5, -23.75);
  ARRAY3(speed_origin, 24.125, 24.25, -24.375);
  ARRAY3(speed_axis, 25.125, 25.25, -25.375);
  REAL(x_start, 26.125);
  REAL(x_end, 27.125);
  REAL(correction_gain, 28.125);
  REAL(window_length, 29.125);
}

// SlaveCommand: the layout pinned, and a sample giving every pinned field a distinct value.
const char* const kSlaveCommandLayout =
    "uint64 revision; int64 stamp_ns; uint32 slave_id; float64[3] scale;";
void Fill(teleop_msgs::msg::SlaveCommand& msg, Sample& sample) {
  INTEGER(revision, 0x1122334455667700ULL + 1);
  INTEGER(stamp_ns, -1000000007LL * 2);
  INTEGER(slave_id, 0xA1B2C300u + 3);
  ARRAY3(scale, 4.125, 4.25, -4.375);
}

#undef INTEGER
#undef REAL
#undef ARRAY3
#undef SEQUENCE
#undef STRING

/// Plain CDR v1 little endian by hand, recording where each field starts (body offsets).
class CdrBuilder {
 public:
  CdrBuilder() : bytes_{0x00, 0x01, 0x00, 0x00} {}
  /// The next primitive starts field `name` (its offset taken after the alignment).
  void Field(const std::string& name) { pending_ = name; }
  void Integer(std::size_t size, std::uint64_t value) {
    Align(size);
    if (!pending_.empty()) {
      offsets_[pending_] = bytes_.size() - 4;
      fields_.push_back(pending_);
      pending_.clear();
    }
    for (std::size_t i = 0; i < size; ++i)
      bytes_.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
  }
  void Real(double value) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &value, 8);
    Integer(8, bits);
  }
  void String(const std::string& s) {
    Integer(4, s.size() + 1);
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    bytes_.push_back(0);
  }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  const std::map<std::string, std::size_t>& offsets() const { return offsets_; }
  /// The field whose bytes hold body offset `offset`.
  std::string FieldAt(std::size_t offset) const {
    std::string name = "(header)";
    for (const std::string& f : fields_) {
      if (offsets_.at(f) <= offset) name = f;
    }
    return name;
  }

 private:
  void Align(std::size_t n) {
    while ((bytes_.size() - 4) % n != 0) bytes_.push_back(0);
  }
  std::vector<std::uint8_t> bytes_;
  std::map<std::string, std::size_t> offsets_;
  std::vector<std::string> fields_;
  std::string pending_;
};

std::size_t IntegerSize(const std::string& type) {
  if (type == "uint64" || type == "int64") return 8;
  if (type == "uint32" || type == "int32") return 4;
  if (type == "uint16" || type == "int16") return 2;
  if (type == "uint8" || type == "int8" || type == "bool" || type == "char") return 1;
  return 0;
}

/// "type[array] name" of a layout table ("uint64 seq; float64[3] position; ...").
std::vector<std::string> LayoutFields(const std::string& table) {
  std::vector<std::string> out;
  std::istringstream in(table);
  for (std::string item; std::getline(in, item, ';');) {
    std::istringstream words(item);
    std::string type, name;
    if (words >> type >> name) out.push_back(type + " " + name);
  }
  return out;
}

const mcap::MsgStruct& IdlStruct(const std::string& name) {
  for (const mcap::MsgStruct& s : mcap::ProjectStructs()) {
    if (s.full_name == "teleop_msgs/msg/" + name) return s;
  }
  throw std::runtime_error("no IDL struct teleop_msgs/msg/" + name);
}

/// The expected bytes of `sample`: the pinned fields with the sample's values, the IDL's fields
/// after them zero (or empty). Fails if the IDL changed a pinned field.
CdrBuilder Expected(const std::string& name, const std::string& table, const Sample& sample) {
  const std::vector<std::string> pinned = LayoutFields(table);
  const mcap::MsgStruct& s = IdlStruct(name);
  CdrBuilder cdr;
  for (std::size_t i = 0; i < std::max(pinned.size(), s.fields.size()); ++i) {
    if (i >= s.fields.size()) {
      ADD_FAILURE() << name << " field " << i + 1 << ": expected '" << pinned[i]
                    << "' (pinned layout), found none in idl/ (a field removed breaks readers)";
      break;
    }
    const mcap::MsgField& f = s.fields[i];
    const std::string idl = f.type + f.array + " " + f.name;
    if (i < pinned.size() && pinned[i] != idl) {
      ADD_FAILURE()
          << name << " field " << i + 1 << ": expected '" << pinned[i]
          << "' (pinned layout), found '" << idl
          << "' in idl/: a layout change breaks every reader of the old one; append "
             "new fields, or update the table in tests/ros2/golden_cdr_test.cpp on purpose";
      break;
    }
    const bool is_pinned = i < pinned.size();
    const bool sequence =
        f.array.rfind("[", 0) == 0 && !std::isdigit(static_cast<unsigned char>(f.array[1]));
    std::size_t count = sequence || f.array.empty() ? 1 : std::stoul(f.array.substr(1));
    cdr.Field(f.name);
    if (f.type.rfind("string", 0) == 0) {
      const auto it = sample.strings.find(f.name);
      EXPECT_TRUE(!is_pinned || it != sample.strings.end())
          << name << "." << f.name << ": no sample value";
      cdr.String(it == sample.strings.end() ? "" : it->second);
    } else if (f.type == "float64") {
      const auto it = sample.reals.find(f.name);
      EXPECT_TRUE(!is_pinned || it != sample.reals.end())
          << name << "." << f.name << ": no sample value";
      std::vector<double> values = it == sample.reals.end() ? std::vector<double>() : it->second;
      if (sequence) {
        cdr.Integer(4, values.size());
        count = values.size();
      }
      values.resize(count, 0.0);
      for (double v : values) cdr.Real(v);
    } else {
      const std::size_t size = IntegerSize(f.type);
      EXPECT_NE(size, 0u) << name << "." << f.name << ": type " << f.type << " not in this test";
      EXPECT_FALSE(sequence) << name << "." << f.name << ": integer sequences not in this test";
      const auto it = sample.integers.find(f.name);
      EXPECT_TRUE(!is_pinned || it != sample.integers.end())
          << name << "." << f.name << ": no sample value";
      std::vector<std::uint64_t> values =
          it == sample.integers.end() ? std::vector<std::uint64_t>() : it->second;
      values.resize(count, 0);
      for (std::uint64_t v : values) cdr.Integer(size, v);
    }
  }
  return cdr;
}

std::string Hex(std::uint8_t b) {
  char text[8];
  std::snprintf(text, sizeof text, "0x%02x", b);
  return text;
}

/// The sample serialised by the type support, byte for byte against `expected`.
template <typename PubSubType, typename Msg>
void CheckBytes(const std::string& name, const Msg& msg, const CdrBuilder& expected) {
  PubSubType type;
  Msg copy = msg;
  eprosima::fastrtps::rtps::SerializedPayload_t out(
      static_cast<std::uint32_t>(type.getSerializedSizeProvider(&copy)()));
  ASSERT_TRUE(type.serialize(&copy, &out)) << name;
  const std::vector<std::uint8_t> found(out.data, out.data + out.length);
  const std::vector<std::uint8_t>& bytes = expected.bytes();
  for (std::size_t i = 0; i < std::min(found.size(), bytes.size()); ++i) {
    if (found[i] != bytes[i]) {
      ADD_FAILURE() << name << " byte " << i << " (field "
                    << (i < 4 ? std::string("(header)") : expected.FieldAt(i - 4)) << "): expected "
                    << Hex(bytes[i]) << ", found " << Hex(found[i]);
      return;
    }
  }
  EXPECT_EQ(found.size(), bytes.size()) << name << ": serialised size (header included)";
}

template <typename PubSubType, typename Msg>
CdrBuilder Check(const std::string& name, const char* table) {
  Msg msg;
  Sample sample;
  Fill(msg, sample);
  CdrBuilder expected = Expected(name, table, sample);
  CheckBytes<PubSubType>(name, msg, expected);
  return expected;
}

TEST(GoldenCdr, BuilderFollowsXcdr1) {
  // The hand builder itself against literal bytes: header, widths, little endian, alignment
  // counted after the header, string length with its NUL.
  CdrBuilder cdr;
  cdr.Integer(1, 0x7f);
  cdr.Integer(4, 0x01020304);
  cdr.Integer(1, 1);
  cdr.Real(1.0);
  cdr.String("ab");
  const std::vector<std::uint8_t> literal{
      0x00, 0x01, 0x00, 0x00,                          // header: CDR_LE, no options
      0x7f, 0,    0,    0,    0x04, 0x03, 0x02, 0x01,  // 0, pad, 4
      0x01, 0,    0,    0,    0,    0,    0,    0,     // 8, pad to 16
      0,    0,    0,    0,    0,    0,    0xf0, 0x3f,  // 16: 1.0
      0x03, 0,    0,    0,    'a',  'b',  0};          // 24: "ab"
  EXPECT_EQ(cdr.bytes(), literal);
}

TEST(GoldenCdr, MasterState) {
  const CdrBuilder cdr =
      Check<teleop_msgs::msg::MasterStatePubSubType, teleop_msgs::msg::MasterState>(
          "MasterState", kMasterStateLayout);
  if (HasFailure()) return;  // The offsets below are of a layout that failed.
  // Body offsets: source_id ends at 20, position is 8-aligned after 4 bytes of padding.
  EXPECT_EQ(cdr.offsets().at("source_id"), 16u);
  EXPECT_EQ(cdr.offsets().at("position"), 24u);
  EXPECT_EQ(cdr.offsets().at("status"), 120u);
  EXPECT_EQ(cdr.offsets().at("buttons"), 124u);
}

TEST(GoldenCdr, ForceCommand) {
  Check<teleop_msgs::msg::ForceCommandPubSubType, teleop_msgs::msg::ForceCommand>(
      "ForceCommand", kForceCommandLayout);
}

TEST(GoldenCdr, ProxyState) {
  Check<teleop_msgs::msg::ProxyStatePubSubType, teleop_msgs::msg::ProxyState>("ProxyState",
                                                                              kProxyStateLayout);
}

TEST(GoldenCdr, SlaveState) {
  Check<teleop_msgs::msg::SlaveStatePubSubType, teleop_msgs::msg::SlaveState>("SlaveState",
                                                                              kSlaveStateLayout);
}

TEST(GoldenCdr, FixtureCommand) {
  const CdrBuilder cdr =
      Check<teleop_msgs::msg::FixtureCommandPubSubType, teleop_msgs::msg::FixtureCommand>(
          "FixtureCommand", kFixtureCommandLayout);
  if (HasFailure()) return;  // The offsets below are of a layout that failed.
  EXPECT_EQ(cdr.offsets().at("fixture"), 16u);
  EXPECT_EQ(cdr.offsets().at("speed_guidance"), 17u);
}

TEST(GoldenCdr, Trajectory) {
  const CdrBuilder cdr =
      Check<teleop_msgs::msg::TrajectoryPubSubType, teleop_msgs::msg::Trajectory>(
          "Trajectory", kTrajectoryLayout);
  if (HasFailure()) return;  // The offsets below are of a layout that failed.
  // "helix": length 6 at 16, bytes at 20..25, start 8-aligned at 32.
  EXPECT_EQ(cdr.offsets().at("curve_type"), 16u);
  EXPECT_EQ(cdr.offsets().at("start"), 32u);
}

TEST(GoldenCdr, SlaveCommand) {
  Check<teleop_msgs::msg::SlaveCommandPubSubType, teleop_msgs::msg::SlaveCommand>(
      "SlaveCommand", kSlaveCommandLayout);
}

}  // namespace
}  // namespace teleop::ros2

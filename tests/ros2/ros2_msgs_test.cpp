// The ROS 2 message package ros2/teleop_msgs (docs/ros2.md) stays in step with idl/: every IDL
// struct has a committed .msg with the same fields, in the same order, with the same types
// (rosidl's spelling, from the IDL built into teleop_mcap at configure time), and names rosidl
// accepts.
#include "msg_files.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace teleop::ros2 {
namespace {

const std::filesystem::path kDir = std::filesystem::path(TELEOP_TEST_SOURCE_DIR) / kMsgDir;

std::string Read(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// "type[array] name" of every field line of a .msg (comments and blank lines dropped).
std::vector<std::string> MsgFields(const std::string& text) {
  std::vector<std::string> fields;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find('#'));
    std::istringstream words(line);
    std::string type, name, extra;
    if (!(words >> type)) continue;
    words >> name;
    fields.push_back(type + " " + name + (words >> extra ? " " + extra : ""));
  }
  return fields;
}

TEST(Ros2Msgs, MsgTextHasTheIdlFieldsAndComments) {
  const std::string idl =
      "// Head line.\nmodule pkg { module msg {\n  @extensibility(FINAL)\n  struct T {\n"
      "    octet status;  // A code,\n                   // continued.\n    // Section.\n"
      "    double p[3];\n    sequence<double> s;  // m.\n"
      "  };\n}; };\n";
  const auto structs = mcap::ParseIdl(idl, "T.idl");
  ASSERT_EQ(structs.size(), 1u);
  const std::string text = MsgText(structs[0], idl, "T.idl");
  EXPECT_NE(text.find("\n# Head line.\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nuint8 status  # A code, continued.\nfloat64[3] p\nfloat64[] s  # m.\n"),
            std::string::npos)
      << text;
  EXPECT_EQ(MsgFields(text),
            (std::vector<std::string>{"uint8 status", "float64[3] p", "float64[] s"}));
}

TEST(Ros2Msgs, EveryIdlStructHasAMsgFileAndNoOther) {
  std::set<std::string> expected;
  for (const mcap::MsgStruct& s : mcap::ProjectStructs()) {
    expected.insert(ShortName(s.full_name) + ".msg");
  }
  ASSERT_FALSE(expected.empty());
  std::set<std::string> found;
  ASSERT_TRUE(std::filesystem::is_directory(kDir)) << kDir;
  for (const auto& entry : std::filesystem::directory_iterator(kDir)) {
    if (entry.path().extension() == ".msg") found.insert(entry.path().filename().string());
  }
  for (const std::string& name : expected) {
    EXPECT_TRUE(found.count(name))
        << kMsgDir << "/" << name
        << ": expected (an IDL struct), found missing; regenerate: " << kRegenerate;
  }
  for (const std::string& name : found) {
    EXPECT_TRUE(expected.count(name))
        << kMsgDir << "/" << name << ": expected no such file (no IDL struct), found one";
  }
}

TEST(Ros2Msgs, MsgFilesHaveTheIdlFieldsInOrder) {
  for (const mcap::MsgStruct& s : mcap::ProjectStructs()) {
    const std::string name = ShortName(s.full_name) + ".msg";
    const std::filesystem::path path = kDir / name;
    if (!std::filesystem::exists(path)) continue;  // Reported by the test above.
    const std::vector<std::string> found = MsgFields(Read(path));
    std::vector<std::string> expected;
    for (const mcap::MsgField& f : s.fields) expected.push_back(f.type + f.array + " " + f.name);
    for (std::size_t i = 0; i < std::max(found.size(), expected.size()); ++i) {
      const std::string e = i < expected.size() ? expected[i] : "(no field)";
      const std::string f = i < found.size() ? found[i] : "(no field)";
      if (e != f) {
        ADD_FAILURE() << kMsgDir << "/" << name << " field " << i + 1 << ": expected '" << e
                      << "' (idl), found '" << f << "'; regenerate: " << kRegenerate;
        break;  // The rest is shifted: one message per file.
      }
    }
  }
}

TEST(Ros2Msgs, NamesAreWhatRosidlAccepts) {
  // rosidl_adapter/parser.py: message names PascalCase, field names lower snake case without
  // a double or trailing underscore.
  const std::regex message("[A-Z][A-Za-z0-9]*");
  const std::regex field("[a-z][a-z0-9_]*");
  for (const mcap::MsgStruct& s : mcap::ProjectStructs()) {
    const std::string name = ShortName(s.full_name);
    EXPECT_TRUE(std::regex_match(name, message)) << name << ": expected PascalCase";
    EXPECT_EQ(s.full_name, "teleop_msgs/msg/" + name) << "expected package teleop_msgs";
    for (const mcap::MsgField& f : s.fields) {
      EXPECT_TRUE(std::regex_match(f.name, field) && f.name.find("__") == std::string::npos &&
                  f.name.back() != '_')
          << name << "." << f.name << ": expected a lower snake case field name, found '" << f.name
          << "'";
    }
  }
}

}  // namespace
}  // namespace teleop::ros2

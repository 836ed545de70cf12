#pragma once
// The ROS 2 message package ros2/teleop_msgs (docs/ros2.md) from idl/*.idl: one .msg per IDL
// struct, fields in the IDL's order with rosidl's spelling (teleop::mcap::ParseIdl), each with
// the IDL's trailing comment. Shared by the generator (ros2_msgs_generate.cpp) and the test that
// keeps the committed files in step (ros2_msgs_test.cpp).
#include <teleop/mcap/ros2msg.hpp>

#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace teleop::ros2 {

/// Where the committed files are, relative to the source tree, and how to regenerate them.
inline const char* kMsgDir = "ros2/teleop_msgs/msg";
inline const char* kRegenerate =
    "cmake --build build --target ros2_msgs_generate && build/tests/ros2_msgs_generate "
    "ros2/teleop_msgs/msg";

/// "X" of "teleop_msgs/msg/X".
inline std::string ShortName(const std::string& full_name) {
  return full_name.substr(full_name.rfind('/') + 1);
}

/// The text between "struct <name>" and its closing "};" in `idl` ("" if absent).
inline std::string StructBody(const std::string& idl, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(idl, m, std::regex("struct\\s+" + name + "\\s*\\{"))) return "";
  const std::size_t begin = static_cast<std::size_t>(m.position(0) + m.length(0));
  const std::size_t end = idl.find("};", begin);
  return idl.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
}

/// The ".msg" text of `s`, parsed from `idl` (the file `idl_file` of idl/).
inline std::string MsgText(const mcap::MsgStruct& s, const std::string& idl,
                           const std::string& idl_file) {
  std::string out = "# Generated from idl/" + idl_file + ": do not edit. Regenerate with\n#   " +
                    std::string(kRegenerate) + "\n";
  // The file's leading comment: what the topic is, who sends it, its QoS.
  std::size_t pos = 0;
  while (idl.compare(pos, 2, "//") == 0) {
    const std::size_t eol = idl.find('\n', pos);
    std::string line = idl.substr(pos + 2, eol == std::string::npos ? eol : eol - pos - 2);
    out += "#" + line + "\n";
    if (eol == std::string::npos) break;
    pos = eol + 1;
  }
  out += "\n";
  // Trailing comments, with their continuation lines (comment-only lines indented deeper than
  // the field; a comment at the field's indentation heads the next fields and is dropped).
  std::vector<std::string> lines;
  std::istringstream body(StructBody(idl, ShortName(s.full_name)));
  for (std::string line; std::getline(body, line);) lines.push_back(line);
  const std::regex continuation("([ \\t]*)//[ \\t]*(.*)");
  for (const mcap::MsgField& f : s.fields) {
    std::string text = f.type + f.array + " " + f.name;
    const std::regex field("([ \\t]*).*\\b" + f.name +
                           "\\s*(\\[[^\\]]*\\])?\\s*;[ \\t]*(//[ \\t]*(.*))?");
    for (std::size_t i = 0; i < lines.size(); ++i) {
      std::smatch m;
      if (!std::regex_match(lines[i], m, field)) continue;
      std::string comment = m[4].str();
      const std::size_t indent = static_cast<std::size_t>(m[1].length());
      for (std::size_t j = i + 1; !comment.empty() && j < lines.size(); ++j) {
        std::smatch c;
        if (!std::regex_match(lines[j], c, continuation) ||
            static_cast<std::size_t>(c[1].length()) <= indent) {
          break;
        }
        comment += " " + c[2].str();
      }
      if (!comment.empty()) text += "  # " + comment;
      break;
    }
    out += text + "\n";
  }
  return out;
}

/// File name ("MasterState.msg") -> text, for every struct of the project's IDL.
inline std::map<std::string, std::string> ProjectMsgFiles() {
  std::map<std::string, std::string> files;
  for (const auto& [idl_file, idl] : mcap::ProjectIdl()) {
    for (const mcap::MsgStruct& s : mcap::ParseIdl(idl, idl_file)) {
      files[ShortName(s.full_name) + ".msg"] = MsgText(s, idl, idl_file);
    }
  }
  return files;
}

}  // namespace teleop::ros2

#include <teleop/dds/settings.hpp>

#include <cctype>

namespace teleop::dds {

std::string CheckNamespace(const std::string& name_space) {
  if (name_space.empty()) return "";
  bool token_start = true;
  for (char c : name_space) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '/') {
      if (token_start) return "empty token (leading, trailing or double '/')";
      token_start = true;
      continue;
    }
    if (!(std::isalnum(u) || c == '_')) return std::string("character '") + c + "' not allowed";
    if (token_start && std::isdigit(u)) return "a token starts with a digit";
    token_start = false;
  }
  if (token_start) return "empty token (leading, trailing or double '/')";
  return "";
}

core::ProblemList Validate(const DdsConfig& config) {
  core::ProblemList p;
  p.Require(config.domain >= 0 && config.domain <= kMaxDomain, "domain",
            "an integer in [0, " + std::to_string(kMaxDomain) + "]", std::to_string(config.domain));
  const std::string ns_problem = CheckNamespace(config.name_space);
  p.Require(ns_problem.empty(), "namespace",
            "ROS-style tokens [A-Za-z_][A-Za-z0-9_]* joined by '/' (" + ns_problem + ")",
            "'" + config.name_space + "'");
  return p;
}

}  // namespace teleop::dds

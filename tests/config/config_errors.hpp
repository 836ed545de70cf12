#pragma once
// What the configuration tests share: the message LoadConfigText throws for a YAML text.

#include <teleop/config/config.hpp>

#include <gtest/gtest.h>

#include <string>

namespace teleop::config {

/// The ConfigError message for `yaml` ("" when it loads).
inline std::string ErrorOf(const std::string& yaml) {
  try {
    LoadConfigText(yaml, "test.yaml");
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

/// `yaml` is refused with a message that contains `expected`.
inline void ExpectError(const std::string& yaml, const std::string& expected) {
  const std::string message = ErrorOf(yaml);
  EXPECT_NE(message.find(expected), std::string::npos)
      << "yaml: " << yaml << "\nmessage: " << message << "\nexpected to contain: " << expected;
}

}  // namespace teleop::config

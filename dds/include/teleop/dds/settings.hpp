#pragma once
// The DDS settings of a node (key `dds` of the configuration) and their rules. Plain C++ without
// Fast DDS, so that the configuration loader checks them when a file is loaded, with the very
// function the participant applies when it starts (one rule, one place).

#include <teleop/core/types.hpp>

#include <string>

namespace teleop::dds {

/// DDS settings shared by every node.
struct DdsConfig {
  int domain = 0;  ///< DDS domain id, 0..232.
  std::string
      name_space;  ///< Inserted after "rt/" in every topic name ("" for none); key `namespace`.
  /// UDPv4 only (the default). false adds Fast DDS's shared-memory transport, which a SIGKILLed
  /// peer can stall (docs/dds.md, "Transports").
  bool udp_only = true;
  /// Keystore of `teleop keys create` (docs/security.md); "" runs without DDS Security. A
  /// relative path is taken from the configuration file's directory. Key `security_dir`.
  std::string security_dir;
};

/// Largest DDS domain id with valid RTPS ports (Fast DDS's default port mapping).
constexpr int kMaxDomain = 232;

/// Empty, or ROS-name tokens ([A-Za-z_][A-Za-z0-9_]*) joined by '/'. Returns "" when valid, else
/// a message saying what is wrong.
std::string CheckNamespace(const std::string& name_space);

/// Every problem of `config` with keys `domain` and `namespace` (the YAML keys under `dds`).
core::ProblemList Validate(const DdsConfig& config);

}  // namespace teleop::dds

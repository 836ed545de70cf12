#pragma once
// Command-line options that pick the DDS domain, namespace and transport, shared by the `teleop`
// subcommands that join a running system.

#include <teleop/config/config.hpp>
#include <teleop/dds/topics.hpp>

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

namespace teleop::tools {

struct DdsOptions {
  std::string config_path;
  std::optional<int> domain;
  std::optional<std::string> name_space;
  bool udp_only = false;
  bool shared_memory = false;

  void Add(CLI::App* cmd, bool config_option) {
    if (config_option) {
      cmd->add_option("-c,--config", config_path, "Configuration file for the dds section")
          ->check(CLI::ExistingFile);
    }
    cmd->add_option("-d,--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
    cmd->add_option("-n,--namespace", name_space, "Topic namespace after rt/");
    auto* udp_flag = cmd->add_flag("--udp-only", udp_only, "UDPv4 only (sets dds.udp_only: true)");
    cmd->add_flag("--shared-memory", shared_memory,
                  "add the shared-memory transport (sets dds.udp_only: false)")
        ->excludes(udp_flag);
  }
  config::DdsConfig Resolve(const config::TeleopConfig& base) const {
    config::DdsConfig dds = base.dds;
    if (domain) dds.domain = *domain;
    if (name_space) dds.name_space = *name_space;
    if (udp_only) dds.udp_only = true;
    if (shared_memory) dds.udp_only = false;
    const std::string problem = dds::CheckNamespace(dds.name_space);
    if (!problem.empty()) {
      throw config::ConfigError("namespace '" + dds.name_space + "': " + problem);
    }
    return dds;
  }
  config::DdsConfig Resolve() const {
    return Resolve(config_path.empty() ? config::TeleopConfig{}
                                       : config::LoadConfigFile(config_path));
  }
};

inline std::string Describe(const config::DdsConfig& d) {
  return "domain " + std::to_string(d.domain) + ", namespace '" + d.name_space + "'";
}

}  // namespace teleop::tools

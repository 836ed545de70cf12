#pragma once
// Command-line options that pick the DDS domain, namespace, transport and security, shared by
// the `teleop` subcommands that join a running system.
//
// Security (docs/security.md): --insecure: off; --secure DIR: the keystore DIR; else
// dds.security_dir of the configuration file (relative to the file); else the keystore `teleop
// launch` keeps for the domain and namespace (dds::DefaultKeystoreDir). A steering or inspection
// command joins insecure only when that keystore does not exist (no secure launch ever ran
// there) and says so; `teleop launch` creates it instead (launch_command.cpp).

#include <teleop/config/config.hpp>
#include <teleop/dds/security.hpp>
#include <teleop/dds/topics.hpp>

#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

namespace teleop::tools {

struct DdsOptions {
  std::string config_path;
  std::optional<int> domain;
  std::optional<std::string> name_space;
  bool udp_only = false;
  bool shared_memory = false;
  std::optional<std::string> secure_dir;
  bool insecure = false;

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
    auto* secure_option = cmd->add_option(
        "--secure", secure_dir,
        "DDS Security with the keystore DIR (default: dds.security_dir, else the keystore "
        "`teleop launch` keeps for the domain and namespace; docs/security.md)");
    cmd->add_flag("--insecure", insecure, "DDS Security off (a system launched with --insecure)")
        ->excludes(secure_option);
  }
  /// The settings of `base` (loaded from `base_path`, "" for none) with the options applied;
  /// security_dir as the header says, without the launcher's default keystore when
  /// `use_default_keystore` is false (the launcher decides about that one itself).
  config::DdsConfig Resolve(const config::TeleopConfig& base, const std::string& base_path,
                            bool use_default_keystore = true) const {
    config::DdsConfig dds = base.dds;
    if (domain) dds.domain = *domain;
    if (name_space) dds.name_space = *name_space;
    if (udp_only) dds.udp_only = true;
    if (shared_memory) dds.udp_only = false;
    const std::string problem = dds::CheckNamespace(dds.name_space);
    if (!problem.empty()) {
      throw config::ConfigError("namespace '" + dds.name_space + "': " + problem);
    }
    namespace fs = std::filesystem;
    if (insecure) {
      dds.security_dir.clear();
    } else if (secure_dir) {
      if (secure_dir->empty())
        throw config::ConfigError("--secure: expected a directory, found ''");
      dds.security_dir = fs::absolute(*secure_dir).lexically_normal().string();
    } else if (!dds.security_dir.empty()) {
      const fs::path dir = dds.security_dir;
      const fs::path from =
          base_path.empty() ? fs::current_path() : fs::absolute(base_path).parent_path();
      dds.security_dir = (dir.is_absolute() ? dir : from / dir).lexically_normal().string();
    } else if (use_default_keystore) {
      const std::string keystore = dds::DefaultKeystoreDir(dds.domain, dds.name_space);
      if (dds::IsKeystore(keystore)) {
        dds.security_dir = keystore;
      } else {
        std::cerr << "teleop: no keystore at " << keystore << " (a secure `teleop launch` on "
                  << "domain " << dds.domain << ", namespace '" << dds.name_space
                  << "' creates it): joining insecure\n";
      }
    }
    if (!dds.security_dir.empty() && !fs::is_directory(dds.security_dir)) {
      throw config::ConfigError(
          "--secure / dds.security_dir: expected a keystore directory of "
          "`teleop keys create`, found '" +
          dds.security_dir + "' (not a directory)");
    }
    return dds;
  }
  /// The same for settings not read from a file (a relative dds.security_dir: from the working
  /// directory).
  config::DdsConfig Resolve(const config::TeleopConfig& base) const { return Resolve(base, ""); }
  config::DdsConfig Resolve() const {
    return Resolve(
        config_path.empty() ? config::TeleopConfig{} : config::LoadConfigFile(config_path),
        config_path);
  }
};

inline std::string Describe(const config::DdsConfig& d) {
  return "domain " + std::to_string(d.domain) + ", namespace '" + d.name_space + "', " +
         (d.security_dir.empty() ? "insecure" : "secure (keystore " + d.security_dir + ")");
}

}  // namespace teleop::tools

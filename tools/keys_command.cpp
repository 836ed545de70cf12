// `teleop keys create DIR`: the keystore of DDS Security (docs/security.md); `teleop keys check
// DIR`: what every node of the keystore would check before it starts.
#include "commands.hpp"

#include <teleop/dds/security.hpp>

#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

namespace teleop::tools {

namespace {

struct KeysArgs {
  std::string dir;
  std::vector<int> slave_ids;
  std::optional<int> slave_count;
  double days = 365.0;
  std::string name_space;
  std::optional<int> domain;
  bool link = false;
  std::optional<int> link_domain;
  bool force = false;
};

int RunCreate(const KeysArgs& args) {
  dds::KeystoreOptions options;
  if (!args.slave_ids.empty() && args.slave_count) {
    std::cerr << "teleop keys create: give --slaves or --slave-count, not both\n";
    return 2;
  }
  if (!args.slave_ids.empty()) options.slave_ids = args.slave_ids;
  if (args.slave_count) {
    options.slave_ids.clear();
    for (int id = 1; id <= *args.slave_count; ++id) options.slave_ids.push_back(id);
  }
  options.valid_days = args.days;
  options.name_space = args.name_space;
  options.domain = args.domain.value_or(-1);
  options.link = args.link;
  options.link_domain = args.link_domain.value_or(-1);
  options.force = args.force;
  try {
    dds::CreateKeystore(args.dir, options);
  } catch (const dds::SecurityError& error) {
    std::cerr << error.what() << "\n";
    return 2;
  }
  std::string slaves;
  for (int id : options.slave_ids) slaves += (slaves.empty() ? "" : ",") + std::to_string(id);
  std::cout << "keystore " << std::filesystem::absolute(args.dir).lexically_normal().string()
            << ": CA, governance, roles master, proxy, cli, launch, monitor, slaves " << slaves
            << (options.link ? ", link (the link emulator: it may write every topic)" : "")
            << "; valid " << args.days << " days; topics of "
            << (options.name_space.empty() ? "any namespace"
                                           : "namespace '" + options.name_space + "'")
            << ", "
            << (options.domain < 0 ? "every domain" : "domain " + std::to_string(options.domain))
            << (options.link_domain < 0 ? "" : " and " + std::to_string(options.link_domain))
            << ".\nKeep ca_key.pem off the machines that run the nodes (it signs new permissions); "
               "run the nodes with --secure DIR.\n";
  return 0;
}

int RunCheck(const std::string& dir, int domain) {
  const std::vector<dds::SecurityRole> roles = dds::KeystoreRoles(dir);
  if (roles.empty()) {
    std::cerr << dir
              << ": no role directory of a keystore found (create one with `teleop keys "
                 "create DIR`)\n";
    return 2;
  }
  int failures = 0;
  for (const dds::SecurityRole& role : roles) {
    try {
      dds::CheckKeystore(dir, role, domain);
      std::cout << role.Name() << ": ok\n";
    } catch (const dds::SecurityError& e) {
      std::cout << role.Name() << ": " << e.what() << "\n";
      ++failures;
    }
  }
  return failures == 0 ? 0 : 2;
}

}  // namespace

void RegisterKeysCommand(CLI::App& app, int& exit_code) {
  auto* keys = app.add_subcommand("keys", "DDS Security keystore (docs/security.md)");
  keys->require_subcommand(1);
  auto args = std::make_shared<KeysArgs>();

  auto* create = keys->add_subcommand(
      "create",
      "Create a CA, one identity per role (master, proxy, slave_<id>, cli, launch, "
      "monitor; link with --link), the signed governance and per-role permissions in DIR");
  create->add_option("dir", args->dir, "Keystore directory (refused if it exists, unless --force)")
      ->required();
  create->add_option("--slaves", args->slave_ids, "Slave ids to make identities for (default 1)")
      ->delimiter(',');
  create->add_option("--slave-count", args->slave_count, "Slave ids 1..N")
      ->check(CLI::Range(1, 1000));
  create->add_option("--days", args->days,
                     "Validity of certificates and permissions, days (default 365)");
  create->add_option("--namespace", args->name_space,
                     "Allow only this topic namespace (default: any namespace)");
  create->add_option("--domain", args->domain, "Allow only this domain (default: 0..232)");
  create->add_flag("--link", args->link,
                   "Also an identity for the link emulator (link_node), which may read and write "
                   "every topic: only for keystores of emulated links");
  create->add_option("--link-domain", args->link_domain,
                     "With --domain and --link: also allow this domain, the topic relay's domain "
                     "B (link.domain)");
  create->add_flag("--force", args->force, "Replace an existing keystore in DIR");
  create->callback([args, &exit_code] { exit_code = RunCreate(*args); });

  auto* check = keys->add_subcommand(
      "check", "Check every role of keystore DIR as a node would before it starts");
  auto check_dir = std::make_shared<std::string>();
  auto check_domain = std::make_shared<int>(0);
  check->add_option("dir", *check_dir, "Keystore directory")->required();
  check->add_option("--domain", *check_domain, "Domain the nodes run on (default 0)")
      ->check(CLI::Range(0, 232));
  check->callback(
      [check_dir, check_domain, &exit_code] { exit_code = RunCheck(*check_dir, *check_domain); });
}

}  // namespace teleop::tools

#pragma once
// Reads the `hosts` section (its keys, and `hosts.list`, a list of entries like `slaves`):
// config.cpp's Parse calls it, so its keys are known and its problems reported with the rest.

#include <teleop/config/hosts_config.hpp>

#include "yaml_tree.hpp"

#include <string>
#include <vector>

namespace teleop::config {

void ReadHosts(yaml_tree::TreeReader& root, HostsConfig& hosts, std::vector<std::string>& problems);

}  // namespace teleop::config

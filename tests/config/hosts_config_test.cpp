// The `hosts` section (config_loader/include/teleop/config/hosts_config.hpp,
// docs/deployment.md): placement of every node, and one test per error, each naming the key, the
// expected and the found value.
#include "config_errors.hpp"

#include <teleop/config/config.hpp>
#include <teleop/config/hosts_config.hpp>

#include <gtest/gtest.h>

#include <string>

namespace teleop::config {
namespace {

const char* kTwoSlaves = "slaves: [{id: 1}, {id: 2}]\n";

/// Loaded as teleop launch does: the whole file validated, then its hosts section read.
HostsConfig Load(const std::string& yaml) {
  LoadConfigText(yaml, "test.yaml");
  return ReadHostsText(yaml, "test.yaml");
}

TEST(HostsConfig, AbsentMeansEveryNodeOnThisMachine) {
  const HostsConfig h = Load("{}");
  EXPECT_FALSE(h.enabled());
  EXPECT_EQ(HostOf(h, "master"), nullptr);
  EXPECT_EQ(h.discovery_port, 11811);
  EXPECT_EQ(h.discovery, "peers");  // Static peers: the discovery DDS Security works with.
  EXPECT_FALSE(h.discovery_server());
}

TEST(HostsConfig, PlacesEveryNodeAndTheLauncherDefaultsToTheProxysHost) {
  const HostsConfig h = Load(std::string(kTwoSlaves) +
                             "hosts:\n"
                             "  list:\n"
                             "    - {name: operator, nodes: [master], "
                             "monotonic_offset_s: 1000}\n"
                             "    - {name: lab, nodes: [proxy, slave:1]}\n"
                             "    - {name: robot2, nodes: [slave:2], "
                             "monotonic_offset_s: -5}\n");
  ASSERT_TRUE(h.enabled());
  ASSERT_EQ(h.list.size(), 3u);
  EXPECT_EQ(HostOf(h, "master")->name, "operator");
  EXPECT_EQ(HostOf(h, "master")->monotonic_offset_s, 1000);
  EXPECT_EQ(HostOf(h, "proxy")->name, "lab");
  EXPECT_EQ(HostOf(h, "slave:1")->name, "lab");
  EXPECT_EQ(HostOf(h, "slave:2")->name, "robot2");
  EXPECT_EQ(HostOf(h, "slave:2")->monotonic_offset_s, -5);
  EXPECT_EQ(LauncherHost(h)->name, "lab");
  EXPECT_FALSE(h.discovery_backup);
}

TEST(HostsConfig, SlavesPlacesEverySlaveNotNamedElsewhere) {
  const HostsConfig h = Load(std::string(kTwoSlaves) +
                             "hosts:\n"
                             "  launcher: a\n"
                             "  discovery: server\n"
                             "  discovery_backup: true\n"
                             "  list:\n"
                             "    - {name: a, nodes: [master, proxy, slave:2]}\n"
                             "    - {name: b, nodes: [slaves]}\n");
  EXPECT_EQ(HostOf(h, "slave:1")->name, "b");
  EXPECT_EQ(HostOf(h, "slave:2")->name, "a");
  EXPECT_EQ(LauncherHost(h)->name, "a");
  EXPECT_TRUE(h.discovery_backup);
  EXPECT_TRUE(h.discovery_server());
}

TEST(HostsConfig, EveryBadPlacementIsNamed) {
  const std::string ok_tail = "    - {name: b, nodes: [proxy, slaves]}\n";
  ExpectError("hosts:\n  list:\n    - {name: a, nodes: [mastr]}\n" + ok_tail,
              "hosts.list[0].nodes[0]: expected one of master, proxy, slaves, slave:ID (an id "
              "of `slaves`), found 'mastr'");
  ExpectError("hosts:\n  list:\n    - {name: a, nodes: [proxy, slaves]}\n",
              "hosts.list: expected master on a host (in one entry's nodes), found it on none");
  ExpectError(
      "hosts:\n  list:\n    - {name: a, nodes: [master]}\n    - {name: b, nodes: "
      "[proxy]}\n",
      "hosts.list: expected slave 1 (slave:1 or slaves) on a host");
  ExpectError("hosts:\n  list:\n    - {name: a, nodes: [master, slave:7]}\n" + ok_tail,
              "hosts.list[0].nodes[1]: expected the id of an entry of `slaves`, found 'slave:7' "
              "(no slave has id 7)");
  ExpectError("hosts:\n  list:\n    - {name: a, nodes: [master, proxy]}\n" + ok_tail,
              "hosts.list[1].nodes[0]: expected proxy on one host, found it again (first at "
              "hosts.list[0].nodes[1])");
  ExpectError("hosts:\n  list:\n    - {name: b, nodes: [master]}\n" + ok_tail,
              "hosts.list[1].name: expected a name no other host has, found 'b' again");
  ExpectError("hosts:\n  list:\n    - {name: 'op-1', nodes: [master]}\n" + ok_tail,
              "hosts.list[0].name: expected 1 to 12 characters of [A-Za-z0-9_] (a host name; sw, "
              "ds and ds2 are the launcher's own), found 'op-1'");
  ExpectError("hosts:\n  launcher: lab\n  list:\n    - {name: a, nodes: [master]}\n" + ok_tail,
              "hosts.launcher: expected the name of a host of hosts.list (a, b), found 'lab'");
  ExpectError("hosts:\n  list:\n    - {name: ds, nodes: [master]}\n" + ok_tail,
              "hosts.list[0].name: expected 1 to 12 characters of [A-Za-z0-9_] (a host name; sw, "
              "ds and ds2 are the launcher's own), found 'ds'");
  ExpectError(
      "hosts:\n  discovery_backup: 3\n  list:\n    - {name: a, nodes: [master]}\n" + ok_tail,
      "hosts.discovery_backup: expected");
  ExpectError(
      "hosts:\n  discovery: multicast\n  list:\n    - {name: a, nodes: [master]}\n" + ok_tail,
      "hosts.discovery: expected peers or server, found 'multicast'");
  ExpectError(
      "hosts:\n  discovery_backup: true\n  list:\n    - {name: a, nodes: [master]}\n" + ok_tail,
      "hosts.discovery_backup: expected false with hosts.discovery peers (no server to back up; "
      "set discovery: server), found true");
  ExpectError("hosts:\n  list:\n    - {name: a, nodes: [master, link]}\n" + ok_tail,
              "(link only with link.enabled), found 'link'");
  ExpectError(
      "link: {enabled: true, domain: 5}\nhosts:\n  list:\n    - {name: a, nodes: "
      "[master]}\n" +
          ok_tail,
      "hosts.list: expected link (link.enabled) on a host");
  ExpectError(
      "hosts:\n  list:\n    - {name: a, nodes: [master], monotonic_offset_s: 1.5}\n" + ok_tail,
      "hosts.list[0].monotonic_offset_s: expected an integer");
  ExpectError(
      "hosts:\n  list:\n    - {name: a, nodes: [master], monotonic_offset_s: 2000000}\n" + ok_tail,
      "hosts.list[0].monotonic_offset_s: expected an integer in [-1000000, 1000000] s, "
      "found 2000000");
  ExpectError("hosts:\n  list:\n    - {name: a, nodes: master}\n" + ok_tail,
              "hosts.list[0].nodes: expected a list of node names");
  ExpectError("hosts:\n  list:\n    - {name: a, nodes: [master], clock: 3}\n" + ok_tail,
              "hosts.list[0].clock: unknown key");
  ExpectError("hosts: {launcher: a}", "hosts.launcher: expected no host without hosts.list");
  ExpectError("hosts:\n  discovery_port: 80\n  list:\n    - {name: a, nodes: [master]}\n" + ok_tail,
              "hosts.discovery_port: expected an integer in [1024, 65534]");
}

// link.relay datagrams (docs/link.md, "Datagrams"): only between emulated hosts, and nothing the
// link separates from the master on the master's host. One domain, so link.domain may equal
// dds.domain.
TEST(HostsConfig, TheDatagramRelayNeedsHostsAndTheMasterOnAHostOfItsOwn) {
  const std::string link = "link: {enabled: true, relay: datagrams, domain: 0}\n";
  const HostsConfig h = Load(link +
                             "hosts:\n  list:\n    - {name: a, nodes: [master, link]}\n"
                             "    - {name: b, nodes: [proxy, slaves]}\n");
  EXPECT_TRUE(h.enabled());
  ExpectError(link, "link.relay: expected topics without emulated hosts");
  ExpectError(link + "hosts:\n  list:\n    - {name: a, nodes: [master, proxy, link]}\n" +
                  "    - {name: b, nodes: [slaves]}\n",
              "hosts.list: expected proxy on a host other than the master's ('a') with link.relay "
              "datagrams (the relay joins that host to the others), found it there");
  ExpectError(link + "hosts:\n  list:\n    - {name: a, nodes: [master, slaves]}\n" +
                  "    - {name: b, nodes: [proxy, link]}\n",
              "hosts.list: expected slaves on a host other than the master's ('a')");
  ExpectError("link: {enabled: true, relay: frames}\n", "link.relay: expected one of");
  ExpectError(
      "link: {enabled: true, domain: 5}\nhosts:\n  discovery: server\n  list:\n"
      "    - {name: a, nodes: [master]}\n    - {name: b, nodes: [proxy, slaves, link]}\n",
      "link.relay: expected datagrams with hosts.discovery server (over the Discovery Server "
      "domains A and B are not kept apart, so the topic relay would forward its own output; "
      "static peers keep them apart), found 'topics'");
  // With static peers (the default) each domain has its own ports: the topic relay is allowed.
  EXPECT_TRUE(
      Load("link: {enabled: true, domain: 5}\nhosts:\n  list:\n"
           "    - {name: a, nodes: [master]}\n    - {name: b, nodes: [proxy, slaves, link]}\n")
          .enabled());
  // The topic relay still needs two domains.
  ExpectError("link: {enabled: true, domain: 0}\n", "link.domain: expected a DDS domain other");
}

}  // namespace
}  // namespace teleop::config

// The `realtime` section (config_loader/include/teleop/config/realtime_config.hpp,
// docs/realtime.md): defaults, reading every key, and one test per error, each naming the key,
// the expected and the found value.
#include "config_errors.hpp"

#include <teleop/config/config.hpp>

#include <gtest/gtest.h>

#include <string>

namespace teleop::config {
namespace {

TEST(RealtimeConfig, OffByDefaultWithTheLoopAboveTheDdsThreads) {
  const TeleopConfig c = LoadConfigText("{}");
  EXPECT_FALSE(c.realtime.enabled);
  EXPECT_TRUE(c.realtime.lock_memory);
  for (const char* node : {"master_node", "proxy_node", "slave_node"}) {
    const RealtimeNodeConfig* r = RealtimeFor(c.realtime, node);
    ASSERT_NE(r, nullptr) << node;
    EXPECT_GT(r->priority, r->dds_priority) << node;
    EXPECT_EQ(r->cpu, -1) << node;
  }
  EXPECT_EQ(RealtimeFor(c.realtime, "link_node"), nullptr);  // Its own rule (docs/link.md).
  EXPECT_EQ(RealtimeFor(c.realtime, "teleop"), nullptr);
}

TEST(RealtimeConfig, ReadsEveryKeyPerNode) {
  const TeleopConfig c = LoadConfigText(
      "realtime: {enabled: true, lock_memory: false, master: {priority: 90, dds_priority: 60, "
      "cpu: 1}, proxy: {priority: 0, dds_priority: 0}, slave: {cpu: 0}}");
  EXPECT_TRUE(c.realtime.enabled);
  EXPECT_FALSE(c.realtime.lock_memory);
  EXPECT_EQ(c.realtime.master.priority, 90);
  EXPECT_EQ(c.realtime.master.dds_priority, 60);
  EXPECT_EQ(c.realtime.master.cpu, 1);
  EXPECT_EQ(c.realtime.proxy.priority, 0);
  EXPECT_EQ(c.realtime.slave.cpu, 0);
  EXPECT_EQ(c.realtime.slave.priority, RealtimeNodeConfig{}.priority);
}

TEST(RealtimeConfig, APriorityBeyondSchedFifoIsNamed) {
  ExpectError("realtime: {master: {priority: 100}}", "realtime.master.priority");
  ExpectError("realtime: {master: {priority: 100}}", "found 100");
  ExpectError("realtime: {proxy: {dds_priority: -1}}", "realtime.proxy.dds_priority");
  ExpectError("realtime: {slave: {priority: 2.5}}", "realtime.slave.priority");
}

TEST(RealtimeConfig, ACpuBelowMinusOneIsNamed) {
  ExpectError("realtime: {master: {cpu: -2}}", "realtime.master.cpu");
}

TEST(RealtimeConfig, DdsThreadsAboveTheLoopAreRefused) {
  ExpectError("realtime: {proxy: {priority: 50, dds_priority: 60}}",
              "realtime.proxy.dds_priority: expected at most realtime.proxy.priority (50: the DDS "
              "threads must not preempt the loop), found 60");
  // A SCHED_OTHER loop (priority 0) with real-time DDS threads is allowed (a choice, documented).
  EXPECT_EQ(ErrorOf("realtime: {proxy: {priority: 0, dds_priority: 60}}"), "");
}

TEST(RealtimeConfig, UnknownKeysAreErrors) {
  ExpectError("realtime: {link: {priority: 10}}", "realtime.link");
  ExpectError("realtime: {master: {prio: 10}}", "realtime.master.prio");
}

}  // namespace
}  // namespace teleop::config

// The checks of `teleop doctor` (tools/doctor_checks.cpp) on facts made up here: each status
// from the facts that should give it, and the fix named where it is not OK.
#include "../../tools/doctor_checks.hpp"

#include <gtest/gtest.h>

#include <cerrno>

namespace teleop::tools::doctor {
namespace {

TEST(DoctorSharedMemory, OkWithoutFastDdsFilesWarnWithTheirCountAndTheCleanCommand) {
  EXPECT_EQ(CheckSharedMemory({}).status, Status::kOk);
  EXPECT_EQ(CheckSharedMemory({"pulse-shm-1", "other"}).status, Status::kOk);
  const CheckResult r =
      CheckSharedMemory({"fastrtps_1a2b", "fastrtps_1a2b_el", "sem.fastrtps_1a2b_mutex", "x"});
  EXPECT_EQ(r.status, Status::kWarn);
  EXPECT_NE(r.detail.find("3 Fast DDS"), std::string::npos) << r.detail;
  EXPECT_NE(r.fix.find("fastdds shm clean"), std::string::npos) << r.fix;
}

TEST(DoctorRealtime, AllowedByCapabilityOrRlimitWarnWithoutFailWithNoRuntime) {
  RealtimeFacts f;
  f.rt_runtime_us = 950000;
  f.cap_sys_nice = true;
  EXPECT_EQ(CheckRealtime(f).status, Status::kOk);
  f.cap_sys_nice = false;
  f.rtprio_soft = 98;
  EXPECT_EQ(CheckRealtime(f).status, Status::kOk);
  f.rtprio_soft = 0;
  const CheckResult warn = CheckRealtime(f);
  EXPECT_EQ(warn.status, Status::kWarn);
  EXPECT_NE(warn.fix.find("rtprio"), std::string::npos) << warn.fix;
  f.rt_runtime_us = -1;  // Unthrottled: still needs the permission.
  EXPECT_EQ(CheckRealtime(f).status, Status::kWarn);
  f.cap_sys_nice = true;
  f.rt_runtime_us = 0;  // Permission, but the kernel gives real-time tasks no time.
  const CheckResult fail = CheckRealtime(f);
  EXPECT_EQ(fail.status, Status::kFail);
  EXPECT_NE(fail.fix.find("sched_rt_runtime_us"), std::string::npos) << fail.fix;
}

TEST(DoctorPorts, TheRtpsWellKnownPortsOfADomain) {
  // RTPS 2.x 9.6.1.1 with PB 7400, DG 250, PG 2: domain 0 discovers on 7400, participant 0's
  // unicast 7410/7411, participant 1's 7412/7413; domain 232 is the last below 65536.
  const RtpsPorts d0 = PortsOfDomain(0, 2);
  EXPECT_EQ(d0.discovery_multicast, 7400);
  EXPECT_EQ(d0.user_multicast, 7401);
  EXPECT_EQ(d0.discovery_unicast, (std::vector<int>{7410, 7412}));
  EXPECT_EQ(d0.user_unicast, (std::vector<int>{7411, 7413}));
  const RtpsPorts d7 = PortsOfDomain(7, 1);
  EXPECT_EQ(d7.discovery_multicast, 7400 + 250 * 7);
  const RtpsPorts last = PortsOfDomain(232, 120);
  EXPECT_EQ(last.discovery_multicast, 65400);
  ASSERT_EQ(last.user_unicast.size(), 63u);  // Id 62: 65411 + 2 * 62 = 65535, the last port.
  EXPECT_EQ(last.user_unicast.back(), 65535);
  EXPECT_EQ(last.discovery_unicast.size(), last.user_unicast.size());
}

TEST(DoctorPorts, FreeOkHeldWarnOtherErrorsFail) {
  EXPECT_EQ(CheckPorts(3, {{8150, 0}, {8160, 0}}).status, Status::kOk);
  const CheckResult held = CheckPorts(3, {{8150, EADDRINUSE}, {8160, 0}});
  EXPECT_EQ(held.status, Status::kWarn);
  EXPECT_NE(held.detail.find("8150"), std::string::npos) << held.detail;
  EXPECT_NE(held.fix.find("--domain"), std::string::npos) << held.fix;
  EXPECT_EQ(CheckPorts(3, {{8150, EADDRINUSE}, {8160, EACCES}}).status, Status::kFail);
}

TEST(DoctorClocks, CoarseClockFailsSlowSourceAndNoSyncWarn) {
  ClockFacts f;
  f.monotonic_resolution_ns = 1;
  f.clocksource = "tsc";
  f.available_clocksources = "tsc hpet acpi_pm";
  f.synchronised = true;
  for (const CheckResult& r : CheckClocks(f)) EXPECT_EQ(r.status, Status::kOk) << r.name;
  f.monotonic_resolution_ns = 4'000'000;  // A jiffies clock at 250 Hz.
  EXPECT_EQ(CheckClocks(f)[0].status, Status::kFail);
  f.monotonic_resolution_ns = 1;
  f.clocksource = "hpet";
  EXPECT_EQ(CheckClocks(f)[1].status, Status::kWarn);
  f.available_clocksources = "hpet acpi_pm";  // Nothing better to switch to.
  EXPECT_EQ(CheckClocks(f)[1].status, Status::kOk);
  f.synchronised = false;
  const CheckResult sync = CheckClocks(f)[2];
  EXPECT_EQ(sync.status, Status::kWarn);
  EXPECT_NE(sync.fix.find("chrony"), std::string::npos);
}

TEST(DoctorDiscoveryServer, ParsesRosDiscoveryServerWithDefaultPortsAndEmptyIds) {
  std::string error;
  const auto a = ParseDiscoveryServers("10.0.0.5:11888;;server.lan", error);
  ASSERT_TRUE(error.empty()) << error;
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].host, "10.0.0.5");
  EXPECT_EQ(a[0].port, 11888);
  EXPECT_EQ(a[1].host, "server.lan");
  EXPECT_EQ(a[1].port, 11811);
  EXPECT_TRUE(ParseDiscoveryServers("", error).empty());
  EXPECT_TRUE(error.empty());
  EXPECT_TRUE(ParseDiscoveryServers("host:99999", error).empty());
  EXPECT_NE(error.find("99999"), std::string::npos) << error;
  EXPECT_TRUE(ParseDiscoveryServers(":11811", error).empty());
  EXPECT_NE(error.find("no host"), std::string::npos) << error;
}

TEST(DoctorDiscoveryServer, NotConfiguredOkUnresolvedUnroutedOrLocalSilentFail) {
  EXPECT_EQ(CheckDiscoveryServers("", "", {}).status, Status::kOk);
  EXPECT_EQ(CheckDiscoveryServers("x:0", "bad port", {}).status, Status::kFail);
  ServerProbe p;
  p.address = {"127.0.0.1", 11811};
  p.local_bound = true;
  EXPECT_EQ(CheckDiscoveryServers("127.0.0.1", "", {p}).status, Status::kOk);
  p.local_bound = false;
  const CheckResult silent = CheckDiscoveryServers("127.0.0.1", "", {p});
  EXPECT_EQ(silent.status, Status::kFail);
  EXPECT_NE(silent.fix.find("fastdds discovery"), std::string::npos) << silent.fix;
  p.local_bound.reset();
  p.route_error = "Network is unreachable";
  EXPECT_EQ(CheckDiscoveryServers("10.1.1.1", "", {p}).status, Status::kFail);
  p.route_error.clear();
  p.resolve_error = "Name or service not known";
  EXPECT_EQ(CheckDiscoveryServers("nowhere", "", {p}).status, Status::kFail);
}

TEST(DoctorStaticPeers, EachProblemFailsOrWarnsWithItsFix) {
  StaticPeersFacts f;
  EXPECT_EQ(CheckStaticPeers(f).status, Status::kOk);  // Not configured.
  f.configured = "10.0.0.1;10.0.0.2";
  f.interface_address = "10.0.0.1";
  f.peers = {{"10.0.0.1", "", true}, {"10.0.0.2", "", false}};
  const CheckResult good = CheckStaticPeers(f);
  EXPECT_EQ(good.status, Status::kOk) << good.detail;
  EXPECT_NE(good.detail.find("2 peer(s)"), std::string::npos) << good.detail;

  StaticPeersFacts both = f;
  both.discovery_server = true;
  EXPECT_EQ(CheckStaticPeers(both).status, Status::kFail);

  StaticPeersFacts bad = f;
  bad.parse_error = "ROS_STATIC_PEERS: expected IPv4 addresses separated by ';', found 'lab'";
  const CheckResult unparsed = CheckStaticPeers(bad);
  EXPECT_EQ(unparsed.status, Status::kFail);
  EXPECT_EQ(unparsed.detail, bad.parse_error);

  StaticPeersFacts foreign = f;
  foreign.interface_local = false;
  const CheckResult elsewhere = CheckStaticPeers(foreign);
  EXPECT_EQ(elsewhere.status, Status::kFail);
  EXPECT_NE(elsewhere.detail.find("no address of this host"), std::string::npos);

  StaticPeersFacts unrouted = f;
  unrouted.peers[1].route_error = "Network is unreachable";
  const CheckResult noroute = CheckStaticPeers(unrouted);
  EXPECT_EQ(noroute.status, Status::kFail);
  EXPECT_NE(noroute.detail.find("10.0.0.2: no route"), std::string::npos) << noroute.detail;

  StaticPeersFacts alone = f;
  alone.peers = {{"10.0.0.2", "", false}};
  const CheckResult unlisted = CheckStaticPeers(alone);
  EXPECT_EQ(unlisted.status, Status::kWarn);
  EXPECT_NE(unlisted.fix.find("add 10.0.0.1"), std::string::npos) << unlisted.fix;
}

TEST(DoctorKeystore, OffOkMissingOrRefusedRoleFailsWithTheRenewCommand) {
  EXPECT_EQ(CheckKeystore({}).status, Status::kOk);
  KeystoreFacts f;
  f.dir = "/etc/teleop/keys";
  EXPECT_EQ(CheckKeystore(f).status, Status::kFail);
  f.is_keystore = true;
  f.roles = 6;
  EXPECT_EQ(CheckKeystore(f).status, Status::kOk);
  f.role_errors = {"master: certificate expired on 2026-01-01"};
  const CheckResult r = CheckKeystore(f);
  EXPECT_EQ(r.status, Status::kFail);
  EXPECT_NE(r.detail.find("expired"), std::string::npos) << r.detail;
  EXPECT_NE(r.fix.find("teleop keys create /etc/teleop/keys --force"), std::string::npos) << r.fix;
}

TEST(DoctorReport, FailOnlyMakesTheExitCodeNonZeroAndFixesArePrintedBelow) {
  const CheckResult ok{"a", Status::kOk, "fine", "unused"};
  const CheckResult warn{"b", Status::kWarn, "hm", "do x"};
  const CheckResult fail{"c", Status::kFail, "bad", "do y"};
  EXPECT_EQ(ExitCode({ok, warn}), 0);
  EXPECT_EQ(ExitCode({ok, fail, warn}), 1);
  EXPECT_EQ(FormatResult(ok), "OK   a: fine\n");
  EXPECT_EQ(FormatResult(fail), "FAIL c: bad\n     fix: do y\n");
}

}  // namespace
}  // namespace teleop::tools::doctor

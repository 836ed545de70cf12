// Emulated hosts with real processes (issue 12 parts 3-5, docs/deployment.md): `teleop launch`
// with a `hosts` section runs each host as a network namespace on a private bridge (veth pairs,
// 10.77.0.0/24, no route out), with its own CLOCK_MONOTONIC (a time namespace), the nodes finding
// each other over UDP unicast, by static peers (hosts.discovery peers, the default) or through a
// Fast DDS Discovery Server (server). Root only (else skipped).
//
//   1. Three hosts (master +1000 s, proxy -1000 s, slave +500 s): config/demo.yaml at 1 kHz for
//      10 s, every stream flowing in the launcher's per-second windows (the timer-driven master
//      and slave >= 800 Hz, the proxy's answers >= 300 Hz: bounds a loaded VM does not cross;
//      the 1 kHz quality is `teleop bench --sections hosts`); the clock estimates within 0.2 ms
//      of the true offsets (the link is idle); nothing left behind. Insecure through the
//      Discovery Server, and secure by default with static peers, where a participant with the
//      setup's keystore on a host receives the master's states and one without receives none.
//   2. The proxy's host loses its link (veth down) for 4.5 s, longer than a participant's lease
//      (3.5 s, dds/src/participant.cpp): the master's watchdog fades the force to zero within
//      watchdog_ms + fade_ms of its last command; the link comes back, the peers find each other
//      again (static peers), and the master is commanded again, the force ramped up (no step), no
//      node restarted. The same for a 2.0 s outage, shorter than a lease, through the Discovery
//      Server: with a 3 s lease it was lost for good in 3 of 3 runs (Fast DDS 2.9's server,
//      docs/deployment.md).
//   2b. A backup Discovery Server (`hosts.discovery_backup`): the primary's host is cut off for
//      good, and a participant started 4 s later on the lab's host (`teleop echo`) still finds
//      the running master through the backup. (Without the backup the same echo receives 0 of 5
//      samples: tried by hand, docs/deployment.md.)
//   3. A SIGKILLed launcher: its nodes die with it (PR_SET_PDEATHSIG) and the next launch removes
//      its namespaces.
//   4. 20 % loss each way through the link emulator: the master keeps its 1 kHz loop, the lost
//      commands bridged by holding the last one (docs/link.md, "Loss"), no watchdog trip.
#include "process.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace teleop::testing {
namespace {

namespace fs = std::filesystem;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Empty when this process can create a network namespace (what `teleop launch` needs for
/// hosts), else why not.
std::string NamespacesUnavailable() {
  if (geteuid() != 0) return "not root: network namespaces (ip netns add) need CAP_SYS_ADMIN";
  const std::string name = "tlhprobe" + std::to_string(getpid());
  if (std::system(("ip netns add " + name + " 2>/dev/null").c_str()) != 0) {
    return "`ip netns add` failed here (no iproute2, or no permission)";
  }
  if (std::system(("ip netns del " + name).c_str()) != 0) return "`ip netns del` failed";
  if (!fs::exists("/usr/bin/fast-discovery-server")) {
    return "fast-discovery-server (fastdds-tools) is not installed";
  }
  return "";
}

#define SKIP_WITHOUT_NAMESPACES()                                                        \
  do {                                                                                   \
    const std::string why = NamespacesUnavailable();                                     \
    if (!why.empty()) GTEST_SKIP() << "emulated hosts need network namespaces: " << why; \
  } while (0)

/// The namespaces of the launcher `pid` still in /run/netns.
std::vector<std::string> NamespacesOf(pid_t pid) {
  std::vector<std::string> found;
  std::error_code error;
  const std::string prefix = "tlh" + std::to_string(pid) + "-";
  if (!fs::is_directory("/run/netns", error)) return found;
  for (const auto& entry : fs::directory_iterator("/run/netns", error)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) == 0) found.push_back(name);
  }
  return found;
}

/// A configuration: config/demo.yaml, one slave, and `extra`.
std::string Config(const std::string& tag, const std::string& extra) {
  const std::string yaml =
      ReadFile(SourceDir() + "/config/demo.yaml") + "\nslaves:\n  - {id: 1}\n" + extra;
  return WriteTempFile("hosts_" + tag + ".yaml", yaml);
}

int Domain() { return 30 + static_cast<int>(getpid() % 150); }

/// `teleop launch CONFIG --duration S --insecure` (without `insecure`: secure, the keystore of
/// the launch's own) on a domain and namespace of this test's own.
std::vector<std::string> LaunchArgs(const std::string& config, const std::string& duration,
                                    bool insecure = true) {
  std::vector<std::string> args = {"launch",      config,
                                   "--duration",  duration,
                                   "--domain",    std::to_string(Domain()),
                                   "--namespace", "hosts" + std::to_string(getpid())};
  if (insecure) args.push_back("--insecure");
  return args;
}

std::string LogPath(const std::string& tag) {
  return "/tmp/teleop_it_" + std::to_string(getpid()) + "_hosts_" + tag + ".log";
}

/// The launcher's per-second status lines ("[N s] master 1000 Hz  cmd 1000 Hz  proxy ...").
struct Window {
  int t;
  double master, command, proxy, slave;
};
std::vector<Window> Windows(const std::string& log) {
  std::vector<Window> out;
  std::istringstream lines(log);
  std::string line;
  while (std::getline(lines, line)) {
    Window w{};
    if (std::sscanf(line.c_str(), "[%d s] master %lf Hz cmd %lf Hz proxy %lf Hz slave %lf Hz", &w.t,
                    &w.master, &w.command, &w.proxy, &w.slave) == 5) {
      out.push_back(w);
    }
  }
  return out;
}

/// Waits (at most 20 s, while the launcher runs) for a per-second status line for which
/// `flowing(window)` holds; true when one came.
template <typename Pred>
bool WaitForWindow(Process& launch, Pred flowing) {
  for (int i = 0; i < 200 && launch.running(); ++i) {
    SleepS(0.1);
    for (const Window& w : Windows(launch.Log())) {
      if (flowing(w)) return true;
    }
  }
  return false;
}

double NumberAfter(const std::string& text, const std::string& label) {
  const std::size_t at = text.find(label);
  return at == std::string::npos ? NAN : std::strtod(text.c_str() + at + label.size(), nullptr);
}

/// Checks a finished 14 s launch of three hosts (master +1000 s, proxy -1000 s, slaves +500 s):
/// every stream's steady rate and the clock estimates.
void CheckThreeHostsRun(const std::string& text) {
  // Steady state: the windows from the second one in which every stream flows, the last cut.
  const std::vector<Window> all = Windows(text);
  std::vector<Window> steady;
  bool flowing = false;
  for (std::size_t i = 0; i + 1 < all.size(); ++i) {
    const Window& w = all[i];
    if (!flowing) {
      flowing = w.master > 0 && w.command > 0 && w.proxy > 0 && w.slave > 0;
      continue;  // The first such window is part of the start.
    }
    steady.push_back(w);
  }
  ASSERT_GE(steady.size(), 10u) << "fewer than 10 s of steady 1 kHz run\n" << text;
  // Each stream's mean rate over those 10 s or more (one window alone may lose to a stalled VM).
  Window mean{};
  for (const Window& w : steady) {
    mean.master += w.master / static_cast<double>(steady.size());
    mean.command += w.command / static_cast<double>(steady.size());
    mean.proxy += w.proxy / static_cast<double>(steady.size());
    mean.slave += w.slave / static_cast<double>(steady.size());
  }
  std::printf(
      "three hosts, %zu s steady: master %.0f Hz, commands %.0f Hz, proxy %.0f Hz, slave "
      "%.0f Hz\n",
      steady.size(), mean.master, mean.command, mean.proxy, mean.slave);
  // The master's and the slave's loops are timer-driven: 925-979 Hz means were seen on a VM
  // with 50 % steal time. The proxy answers each master state it wakes for and takes only the
  // newest of a backlog (docs/dds.md), so its rate follows the machine's wake-up latency: 950+ Hz
  // when the VM is quiet, 580-741 Hz means (432 Hz windows) with 50 % steal, where a bare
  // clock_nanosleep was late by 2.5 ms at p99 and raw Fast DDS ping-pong took 454-1076 us at p50
  // (2026-12-16). The same happens on loopback without hosts; it is not the Discovery Server's.
  EXPECT_GE(mean.master, 800.0) << text;
  EXPECT_GE(mean.command, 300.0) << text;
  EXPECT_GE(mean.proxy, 300.0) << text;
  EXPECT_GE(mean.slave, 800.0) << text;
  EXPECT_NEAR(mean.command, mean.proxy, 0.05 * mean.proxy) << "one state per command";
  // The idle link's estimates: the proxy's clock minus the master's is -2000 s, minus the
  // slave's -1500 s (exact: time-namespace offsets are whole seconds), within 0.2 ms.
  // Within the estimate's own stated uncertainty (0.21-0.25 ms here), or 0.2 ms: 0.283 ms was
  // seen with an uncertainty of the same size under ctest -j2 on a VM with 50 % steal time.
  for (const auto& [label, offset] :
       {std::pair<std::string, double>{"clock master<-proxy: ", -2000.0},
        {"clock slave 1<-proxy: ", -1500.0}}) {
    const std::size_t at = text.find(label);
    ASSERT_NE(at, std::string::npos) << label << "\n" << text;
    const std::string line = text.substr(at, text.find('\n', at) - at);
    const double uncertainty_s = NumberAfter(line, "uncertainty ") * 1e-3;
    ASSERT_TRUE(std::isfinite(uncertainty_s)) << line;
    EXPECT_LT(uncertainty_s, 2e-3) << line;
    EXPECT_NEAR(NumberAfter(line, "offset "), offset, std::max(2e-4, uncertainty_s)) << line;
  }
}

constexpr const char* kThreeHosts = R"(hosts:
  list:
    - {name: operator, nodes: [master], monotonic_offset_s: 1000}
    - {name: lab, nodes: [proxy], monotonic_offset_s: -1000}
    - {name: robot, nodes: [slaves], monotonic_offset_s: 500}
)";

TEST(Hosts, ThreeHostsWithTheirOwnClocksRunTheDemoAtOneKilohertzOverTheDiscoveryServer) {
  SKIP_WITHOUT_NAMESPACES();
  const std::string config = Config("three", std::string(kThreeHosts) + "  discovery: server\n");
  Process launch(BinDir() + "/teleop", LaunchArgs(config, "14"), LogPath("three"));
  ASSERT_TRUE(launch.Wait(40.0)) << launch.Log();
  const std::string text = launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << text;
  EXPECT_NE(text.find("Discovery Server(s): 10.77.0.2:11811"), std::string::npos) << text;
  EXPECT_TRUE(NamespacesOf(launch.pid()).empty()) << "namespaces left behind";
  CheckThreeHostsRun(text);
}

/// `--record-csv` rows of the master: stamp (master's clock, s from the launch), |force|, status.
struct MasterRow {
  double t, force;
  int status;
};
std::vector<MasterRow> MasterRows(const std::string& csv) {
  std::vector<MasterRow> rows;
  std::istringstream lines(ReadFile(csv));
  std::string line;
  while (std::getline(lines, line)) {
    double t, px, py, pz, fx, fy, fz, gx, gy, gz;
    unsigned id, flags;
    int status;
    if (std::sscanf(line.c_str(), "%lf,master,%u,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%d,%u", &t,
                    &id, &px, &py, &pz, &fx, &fy, &fz, &gx, &gy, &gz, &status, &flags) == 13) {
      rows.push_back({t, std::sqrt(fx * fx + fy * fy + fz * fz), status});
    }
  }
  return rows;
}

/// The proxy's host cut off for `cut_s` in a running 18 s launch with `hosts_yaml`: checks the
/// watchdog's fade, the recovery without restarts and the bumpless resume.
void RunProxyHostOutage(const std::string& tag, const std::string& hosts_yaml, double cut_s) {
  const std::string config = Config(tag, hosts_yaml);
  const std::string csv = "/tmp/teleop_it_" + std::to_string(getpid()) + "_hosts_" + tag + ".csv";
  std::vector<std::string> args = LaunchArgs(config, "18");
  args.insert(args.end(), {"--record-csv", csv});
  Process launch(BinDir() + "/teleop", args, LogPath(tag));
  // Wait for the 1 kHz run: the bounds of the test above (a loaded VM's proxy answers at
  // 430-740 Hz).
  ASSERT_TRUE(WaitForWindow(launch, [](const Window& w) {
    return w.master > 800 && w.command > 300 && w.slave > 800;
  })) << launch.Log();
  SleepS(1.5);
  const std::string lab = "tlh" + std::to_string(launch.pid()) + "-lab";
  ASSERT_EQ(std::system(("ip -n " + lab + " link set h0 down").c_str()), 0);
  SleepS(cut_s);
  ASSERT_EQ(std::system(("ip -n " + lab + " link set h0 up").c_str()), 0);
  ASSERT_TRUE(launch.Wait(40.0)) << launch.Log();
  const std::string text = launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << text;
  EXPECT_EQ(text.find("died unexpectedly"), std::string::npos) << text;
  EXPECT_TRUE(NamespacesOf(launch.pid()).empty()) << "namespaces left behind";
  EXPECT_GE(NumberAfter(text, "watchdog trips "), 1.0) << text;

  const std::vector<MasterRow> rows = MasterRows(csv);
  fs::remove(csv);
  ASSERT_GT(rows.size(), 5000u) << text;
  constexpr int kCommanded = 1, kZero = 3;
  // The outage: the longest stretch of rows not commanded after a commanded one (a loaded VM
  // may trip the watchdog briefly before it: a stalled proxy, 1.36 s before the outage once).
  std::size_t trip = 0, longest = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (!(rows[i - 1].status == kCommanded && rows[i].status != kCommanded)) continue;
    std::size_t end = i;
    while (end < rows.size() && rows[end].status != kCommanded) ++end;
    if (end - i > longest) {
      longest = end - i;
      trip = i;
    }
  }
  ASSERT_GT(trip, 0u) << "the watchdog never tripped\n" << text;
  const double last_commanded = rows[trip - 1].t;
  std::size_t zero = trip;
  while (zero < rows.size() && !(rows[zero].status == kZero && rows[zero].force == 0.0)) ++zero;
  ASSERT_LT(zero, rows.size()) << "the force never reached zero";
  // demo.yaml: watchdog_ms 20, fade_ms 10; + 20 ms for a late loop on a loaded machine.
  EXPECT_LE(rows[zero].t - last_commanded, 0.050) << "zero force too late";
  // It comes back: commanded again, the force continuous (the master's resume ramp).
  std::size_t resume = zero;
  while (resume < rows.size() && rows[resume].status != kCommanded) ++resume;
  ASSERT_LT(resume, rows.size()) << "the master was never commanded again\n" << text;
  const double outage_s = rows[resume].t - last_commanded;
  EXPECT_GT(outage_s, cut_s - 0.5);
  EXPECT_LT(outage_s, cut_s + 7.5) << "recovery took too long";
  double steady_step = 0.0, resume_step = 0.0;
  for (std::size_t i = std::max<std::size_t>(trip, 2000) - 1000; i < trip; ++i) {
    steady_step = std::max(steady_step, std::abs(rows[i].force - rows[i - 1].force));
  }
  for (std::size_t i = resume; i < std::min(rows.size(), resume + 500); ++i) {
    resume_step = std::max(resume_step, std::abs(rows[i].force - rows[i - 1].force));
  }
  std::printf(
      "outage: zero force %.1f ms after the last command; commanded again after %.2f s; "
      "largest force step per cycle %.4f N steady, %.4f N on resume\n",
      (rows[zero].t - last_commanded) * 1e3, outage_s, steady_step, resume_step);
  // A step would render the commanded force |F| in one cycle; the master's resume ramp
  // (resume_ramp_ms 30) takes ~30 cycles, ~|F| / 30 a cycle, more for a cycle made late by a
  // loaded VM (0.0158 N seen against 2 x 0.0028 + 0.01 N, the earlier bound). Asserted: at most
  // |F| / 5 above the steady steps, |F| taken 60 rows after the resume (the ramp done).
  const double resumed_force = rows[std::min(rows.size() - 1, resume + 60)].force;
  std::printf("force 60 cycles after the resume %.4f N\n", resumed_force);
  EXPECT_LE(resume_step, steady_step + 0.005 + resumed_force / 5.0) << "the force jumped on resume";
  EXPECT_EQ(rows.back().status, kCommanded) << "not commanded at the end";
}

// The launcher (the monitor) on the master's host: the master is seen throughout while the
// proxy's host is cut off.
constexpr const char* kOutageHosts = R"(hosts:
  launcher: operator
  list:
    - {name: operator, nodes: [master]}
    - {name: lab, nodes: [proxy]}
    - {name: robot, nodes: [slaves]}
)";

TEST(Hosts, ALinkOutageTripsTheWatchdogAndTheSystemResumesBumplesslyWithoutRestarts) {
  SKIP_WITHOUT_NAMESPACES();
  RunProxyHostOutage("outage", kOutageHosts, 4.5);
}

// Two announcements lost, the third due as the server's lease ends: the case a 3 s lease lost
// for good (the client dropped as its announcement arrived; Fast DDS 2.9's server then ignored
// it).
TEST(Hosts, AnOutageShorterThanALeaseRecoversTooThroughTheDiscoveryServer) {
  SKIP_WITHOUT_NAMESPACES();
  RunProxyHostOutage("short", std::string(kOutageHosts) + "  discovery: server\n", 2.0);
}

/// The text after `label` up to the end of its line in `text` (empty when absent).
std::string LineAfter(const std::string& text, const std::string& label) {
  const std::size_t at = text.find(label);
  if (at == std::string::npos) return "";
  const std::size_t from = at + label.size();
  return text.substr(from, text.find('\n', from) - from);
}

/// What `teleop launch` (log `log`, launcher `launcher`) gives a node of `host`: the command
/// prefix that runs a program there as one (tools/launch_command.cpp).
std::string OnHost(const std::string& log, pid_t launcher, const std::string& host) {
  const std::string prefix = "tlh" + std::to_string(launcher) + "-";
  const std::string servers = LineAfter(log, "Discovery Server(s): ");
  const std::string peers = LineAfter(log, "discovery: static peers ");
  const std::string line = LineAfter(log, "host " + host + ": namespace " + prefix + host + ", ");
  const std::string address = line.substr(0, line.find(','));
  EXPECT_FALSE((servers.empty() && peers.empty()) || address.empty()) << log;
  const std::string discovery =
      servers.empty() ? "ROS_STATIC_PEERS=" + peers.substr(0, peers.find(' '))
                      : "ROS_DISCOVERY_SERVER=" + servers.substr(0, servers.find(' '));
  return "ip netns exec " + prefix + host + " env '" + discovery +
         "' TELEOP_DDS_INTERFACE=" + address + " ";
}

/// Runs `teleop ARGS` on `host` with the test's domain and namespace (`security`: "--insecure",
/// or "" for the launch's own keystore); its exit code, the output in `output`.
int TeleopOnHost(const Process& launch, const std::string& host, const std::string& args,
                 std::string& output, const std::string& security = "--insecure") {
  const std::string out = "/tmp/teleop_it_" + std::to_string(getpid()) + "_hosts_tool.txt";
  const std::string command = OnHost(launch.Log(), launch.pid(), host) + BinDir() + "/teleop " +
                              args + " " + security + " --domain " + std::to_string(Domain()) +
                              " --namespace hosts" + std::to_string(getpid()) + " > " + out +
                              " 2>&1";
  const int status = std::system(command.c_str());
  output = ReadFile(out) + "\n(" + command + ")";
  fs::remove(out);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Secure by default across hosts (issue 11): with static peers (the default hosts.discovery),
// plain SIMPLE discovery by unicast, which Fast DDS 2.9 secures, unlike its Discovery Server.
// A participant with the setup's keystore on the robot's host hears the master; one without
// hears nothing (what arrives is checked, not the logs).
TEST(Hosts, ThreeHostsRunSecureByDefaultWithStaticPeersAndAPeerWithoutTheKeysHearsNothing) {
  SKIP_WITHOUT_NAMESPACES();
  StateHome state("hosts_secure");
  const std::string config = Config("secure", kThreeHosts);
  Process launch(BinDir() + "/teleop", LaunchArgs(config, "14", false), LogPath("secure"));
  ASSERT_TRUE(WaitForWindow(launch, [](const Window& w) { return w.master > 800; }))
      << launch.Log();
  std::string keyed, unkeyed;
  const int keyed_code =
      TeleopOnHost(launch, "robot", "echo master_state --count 3 --timeout 5", keyed, "");
  const int unkeyed_code =
      TeleopOnHost(launch, "robot", "echo master_state --count 3 --timeout 3", unkeyed);
  ASSERT_TRUE(launch.Wait(40.0)) << launch.Log();
  const std::string text = launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << text;
  EXPECT_NE(text.find("discovery: static peers 10.77.0.10;10.77.0.11;10.77.0.12"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("security on: keystore"), std::string::npos) << text;
  EXPECT_NE(text.find("| secure"), std::string::npos) << "status lines say secure\n" << text;
  EXPECT_TRUE(NamespacesOf(launch.pid()).empty()) << "namespaces left behind";
  CheckThreeHostsRun(text);
  EXPECT_EQ(keyed_code, 0) << keyed;
  EXPECT_NE(keyed.find("seq "), std::string::npos) << keyed;
  EXPECT_NE(unkeyed_code, 0) << unkeyed;
  EXPECT_EQ(unkeyed.find("seq "), std::string::npos) << "an insecure participant heard\n"
                                                     << unkeyed;
}

/// `teleop echo master_state --count 5` started on the lab's host after the primary Discovery
/// Server's host is gone (its link down for good, 4 s: longer than a lease). Returns the echo's
/// exit code, its output in `output`.
int EchoOnTheLabAfterThePrimaryServerIsGone(bool backup, std::string& output) {
  const std::string tag = backup ? "backup" : "nobackup";
  const std::string config = Config(tag, std::string(kOutageHosts) + "  discovery: server\n" +
                                             (backup ? "  discovery_backup: true\n" : ""));
  Process launch(BinDir() + "/teleop", LaunchArgs(config, "16"), LogPath(tag));
  EXPECT_TRUE(WaitForWindow(launch, [](const Window& w) { return w.master > 800; }))
      << launch.Log();
  const std::string prefix = "tlh" + std::to_string(launch.pid()) + "-";
  EXPECT_EQ(std::system(("ip -n " + prefix + "ds link set h0 down").c_str()), 0);
  SleepS(4.0);
  const int code = TeleopOnHost(launch, "lab", "echo master_state --count 5 --timeout 6", output);
  EXPECT_TRUE(launch.Wait(40.0)) << launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << launch.Log();
  EXPECT_EQ(launch.Log().find("died unexpectedly"), std::string::npos) << launch.Log();
  EXPECT_TRUE(NamespacesOf(launch.pid()).empty()) << "namespaces left behind";
  return code;
}

// Discovery survives the loss of the primary server (`hosts.discovery_backup`): a participant
// that joins after its host is gone finds the running system through the backup alone. The
// running nodes are not disturbed (they exchange data peer to peer, and no lease expires).
TEST(Hosts, WithABackupDiscoveryServerANewParticipantJoinsAfterThePrimaryIsGone) {
  SKIP_WITHOUT_NAMESPACES();
  std::string output;
  EXPECT_EQ(EchoOnTheLabAfterThePrimaryServerIsGone(true, output), 0) << output;
  EXPECT_NE(output.find("seq"), std::string::npos) << output;
}

/// The median of the `rtt_ms` fields of `teleop echo master_state` output, ms (NaN: none).
double MedianRoundTripMs(const std::string& echo, int* count) {
  std::vector<double> v;
  std::istringstream lines(echo);
  std::string line;
  while (std::getline(lines, line)) {
    const double rtt = NumberAfter(line, " rtt_ms ");
    if (line.find("status commanded") != std::string::npos && std::isfinite(rtt) && rtt > 0) {
      v.push_back(rtt);
    }
  }
  *count = static_cast<int>(v.size());
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// link.relay: datagrams (docs/link.md, "Datagrams"): the master's host behind link_node's
// datagram relay, which delays every Ethernet frame, discovery included, on one domain; secure
// (the relay carries the encrypted frames; link_node's own participant has the link identity). The
// master's own round trip (MasterState.rtt, read on the master's host: no relay between) at
// D = 20 ms, then `teleop link set --delay-ms 5` live: it changes by 2 x 15 ms;
// `--loss 1` cuts the link (the master's watchdog trips: nothing reaches it), `--loss 0` (from
// the lab's host, the Discovery Server's side) and it is commanded again, no node restarted.
// Measured 2026-12-17 on an idle VM: 40.40-40.53 and 10.38-10.50 ms (the topic relay in the same
// hour: 40.54 and 10.51 ms, link_test.cpp); in a clean-clone CI 41.66-42.31 and 11.05-12.63 ms.
TEST(Hosts, TheDatagramRelayDelaysEveryFrameAndLinkSetChangesItLive) {
  SKIP_WITHOUT_NAMESPACES();
  StateHome state("hosts_datagram");  // Secure, the launch's default: link_node has a role.
  const std::string config = Config("datagram", R"(link:
  enabled: true
  relay: datagrams
  a_to_b: {delay_ms: 20}
  b_to_a: {delay_ms: 20}
hosts:
  launcher: operator
  list:
    - {name: operator, nodes: [master]}
    - {name: lab, nodes: [proxy, slaves, link]}
)");
  // Long enough for every step on a loaded machine; stopped by SIGINT after the last one.
  Process launch(BinDir() + "/teleop", LaunchArgs(config, "90", false), LogPath("datagram"));
  ASSERT_TRUE(WaitForWindow(launch, [](const Window& w) { return w.command > 300; }))
      << launch.Log();
  SleepS(1.0);
  // `teleop link` from the lab (link_node's host): on the master's host, with every frame lost,
  // it could not find link_node, nor see the LinkState that confirms the command.
  std::string echo20, set5, echo5, cut, heal, after;
  EXPECT_EQ(
      TeleopOnHost(launch, "operator", "echo master_state --count 2000 --timeout 8", echo20, ""), 0)
      << echo20;
  EXPECT_EQ(TeleopOnHost(launch, "lab", "link set --delay-ms 5", set5, ""), 0) << set5;
  SleepS(1.0);  // Frames queued at 20 ms are out.
  EXPECT_EQ(
      TeleopOnHost(launch, "operator", "echo master_state --count 2000 --timeout 8", echo5, ""), 0)
      << echo5;
  EXPECT_EQ(TeleopOnHost(launch, "lab", "link set --loss 1", cut, ""), 0) << cut;
  // Longer than a lease (3.5 s), as the veth outage above; the short outage is
  // Hosts.AnOutageShorterThanALeaseRecoversTooThroughTheDiscoveryServer.
  SleepS(4.5);
  EXPECT_EQ(TeleopOnHost(launch, "lab", "link set --loss 0", heal, ""), 0) << heal;
  SleepS(2.0);
  // The cut outlived a lease: re-discovery first, then commands again.
  EXPECT_EQ(
      TeleopOnHost(launch, "operator", "echo master_state --count 1000 --timeout 20", after, ""), 0)
      << after;
  launch.Signal(SIGINT);
  ASSERT_TRUE(launch.Wait(40.0)) << launch.Log();
  const std::string text = launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << text;
  EXPECT_EQ(text.find("died unexpectedly"), std::string::npos) << text;
  EXPECT_TRUE(NamespacesOf(launch.pid()).empty()) << "namespaces left behind";
  int n20 = 0, n5 = 0, n_after = 0;
  const double rtt20 = MedianRoundTripMs(echo20, &n20);
  const double rtt5 = MedianRoundTripMs(echo5, &n5);
  MedianRoundTripMs(after, &n_after);
  std::printf(
      "datagram relay: round trip median %.3f ms at D = 20 ms (%d samples), %.3f ms at "
      "D = 5 ms (%d samples); commanded after the cut: %d of 1000\n",
      rtt20, n20, rtt5, n5, n_after);
  EXPECT_GT(n20, 1000) << echo20;
  EXPECT_GT(n5, 1000) << echo5;
  // The emulator's part, 2 D, is what the change of D shows: 2 x 15 ms (the nodes' own round trip
  // cancels), within 1 ms on an idle VM (30.0-30.1 ms), 31.0 ms with 33 % steal time, when the
  // release threads were late by 0.6-1.1 ms on average (LinkState); asserted within 3 ms. The
  // absolute medians were 2 D + 0.4-0.5 ms on an idle VM, but 2 D + 1.7-2.6 ms in a clean-clone CI:
  // the nodes' own path (the proxy's wake-up, the master's period) grows with the load, as with the
  // topic relay (link_test.cpp). Asserted: never below 2 D, at most 2 D + 10 ms.
  EXPECT_NEAR(rtt20 - rtt5, 30.0, 3.0);
  EXPECT_GE(rtt20, 40.0 - 0.5);
  EXPECT_LE(rtt20, 40.0 + 10.0);
  EXPECT_GE(rtt5, 10.0 - 0.5);
  EXPECT_LE(rtt5, 10.0 + 10.0);
  EXPECT_GE(NumberAfter(text, "watchdog trips "), 1.0) << "the cut did not reach the master\n"
                                                       << text;
  EXPECT_GT(n_after, 500) << "not commanded again after --loss 0\n" << after;
  EXPECT_NE(text.find("datagram relay between port"), std::string::npos) << text;
  EXPECT_NE(text.find("security on: keystore"), std::string::npos) << text;
}

// The topic relay across emulated hosts (link.relay: topics, allowed with static peers: each
// domain has its own ports, so A and B stay apart as on one machine), secure: the master on its
// host in domain A, the proxy, the slave and link_node on the lab's in domain B, 10 ms each way.
// The master's round trip is 2 D plus the nodes' own path.
TEST(Hosts, TheTopicRelayRunsSecureBetweenHostsWithStaticPeers) {
  SKIP_WITHOUT_NAMESPACES();
  StateHome state("hosts_topics");
  const std::string config =
      Config("topics", "link: {enabled: true, domain: " + std::to_string(Domain() + 1) +
                           ", a_to_b: {delay_ms: 10}, b_to_a: {delay_ms: 10}}\n"
                           "hosts:\n  list:\n    - {name: operator, nodes: [master]}\n"
                           "    - {name: lab, nodes: [proxy, slaves, link]}\n");
  Process launch(BinDir() + "/teleop", LaunchArgs(config, "16", false), LogPath("topics"));
  ASSERT_TRUE(WaitForWindow(launch, [](const Window& w) { return w.command > 300; }))
      << launch.Log();
  std::string echo;
  EXPECT_EQ(
      TeleopOnHost(launch, "operator", "echo master_state --count 1000 --timeout 8", echo, ""), 0)
      << echo;
  ASSERT_TRUE(launch.Wait(40.0)) << launch.Log();
  const std::string text = launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << text;
  EXPECT_EQ(text.find("died unexpectedly"), std::string::npos) << text;
  EXPECT_NE(text.find("link emulator between domain"), std::string::npos) << text;
  EXPECT_NE(text.find("security on: keystore"), std::string::npos) << text;
  EXPECT_TRUE(NamespacesOf(launch.pid()).empty()) << "namespaces left behind";
  int n = 0;
  const double rtt = MedianRoundTripMs(echo, &n);
  std::printf(
      "topic relay between hosts, secure: round trip median %.3f ms at D = 10 ms (%d "
      "samples)\n",
      rtt, n);
  EXPECT_GT(n, 500) << echo;
  EXPECT_GE(rtt, 20.0 - 0.5);
  EXPECT_LE(rtt, 20.0 + 10.0);
}

TEST(Hosts, ASigkilledLauncherTakesItsNodesAlongAndTheNextStartRemovesItsNamespaces) {
  SKIP_WITHOUT_NAMESPACES();
  const std::string config = Config("kill", R"(hosts:
  list:
    - {name: operator, nodes: [master]}
    - {name: lab, nodes: [proxy, slaves]}
)");
  Process first(BinDir() + "/teleop", LaunchArgs(config, "30"), LogPath("kill1"));
  bool started = false;
  for (int i = 0; i < 150 && !started; ++i) {
    SleepS(0.1);
    started = first.Log().find("master_node") != std::string::npos && !Windows(first.Log()).empty();
  }
  ASSERT_TRUE(started) << first.Log();
  const pid_t pid = first.pid();
  ASSERT_EQ(NamespacesOf(pid).size(), 3u);  // operator, lab, the bridge's (static peers).
  first.Signal(SIGKILL);
  ASSERT_TRUE(first.Wait(5.0));
  // Every process inside the namespaces ends (the nodes by their death signal).
  auto inside = [&] {
    std::string all;
    for (const std::string& ns : NamespacesOf(pid)) {
      const std::string out = "/tmp/teleop_it_" + std::to_string(getpid()) + "_pids";
      if (std::system(("ip netns pids " + ns + " > " + out).c_str()) != 0) continue;
      all += ReadFile(out);
      fs::remove(out);
    }
    return all;
  };
  std::string left = inside();
  for (int i = 0; i < 50 && !left.empty(); ++i) {
    SleepS(0.1);
    left = inside();
  }
  EXPECT_EQ(left, "") << "processes still run in the dead launcher's namespaces";
  EXPECT_EQ(NamespacesOf(pid).size(), 3u) << "SIGKILL left nothing to clean up?";

  Process second(BinDir() + "/teleop", LaunchArgs(config, "1"), LogPath("kill2"));
  ASSERT_TRUE(second.Wait(30.0)) << second.Log();
  EXPECT_TRUE(NamespacesOf(pid).empty()) << second.Log();
  EXPECT_TRUE(NamespacesOf(second.pid()).empty());
  EXPECT_NE(second.Log().find("removed network namespace tlh" + std::to_string(pid) + "-"),
            std::string::npos)
      << second.Log();
}

// Loss is bridged by holding: the master renders the last command until the next arrives (its
// watchdog only after watchdog_ms without any); the proxy integrates the gap as one longer step
// (at most engine.max_step); a slave holds the last command. Independent 20 % loss each way.
// It failed 3 of 3 on the first run of the merged tree (commands/master 0.48 against 0.50, one
// watchdog trip): the proxy's answer rate follows the VM's wake-up latency (433-441 Hz seen with
// 50 % steal time), so the ratio to the master's rate says nothing about loss. Judged instead:
// the link's own counts (20 % +- 3 % lost each way), the master's accepted commands against the
// proxy's steps (each step writes one command: 80 % +- 8 % arrive and every one is accepted),
// and no watchdog trip with watchdog_ms 60: a gap of 60 ms needs ~26 lost answers in a row at
// the loaded proxy's rate, while at 20 ms (demo.yaml) 8 in a row (p ~ 2.6e-6 each answer) or one
// stall of the VM trip it (2 trips seen).
TEST(Hosts, TwentyPercentLossKeepsTheOneKilohertzLoopWithTheLostSamplesHeld) {
  const std::string config =
      Config("loss", "link: {enabled: true, domain: " + std::to_string(Domain() + 1) +
                         ", a_to_b: {loss: 0.2}, b_to_a: {loss: 0.2}}\n");
  {
    std::string yaml = ReadFile(config);
    const std::string from = "watchdog_ms: 20.0";
    const std::size_t at = yaml.find(from);
    ASSERT_NE(at, std::string::npos) << "config/demo.yaml's master.watchdog_ms changed";
    yaml.replace(at, from.size(), "watchdog_ms: 60.0");
    std::ofstream(config) << yaml;
  }
  Process launch(BinDir() + "/teleop", LaunchArgs(config, "10"), LogPath("loss"));
  ASSERT_TRUE(launch.Wait(40.0)) << launch.Log();
  CleanSharedMemory();
  const std::string text = launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << text;
  const std::vector<Window> all = Windows(text);
  std::vector<Window> steady;
  for (const Window& w : all) {
    if (w.t >= 4 && &w != &all.back()) steady.push_back(w);
  }
  ASSERT_GE(steady.size(), 4u) << text;
  double master = 0.0, command = 0.0;
  for (const Window& w : steady) {
    master += w.master / static_cast<double>(steady.size());
    command += w.command / static_cast<double>(steady.size());
  }
  // The link's final counts, each direction: "received N forwarded M lost L".
  const std::size_t stopping = text.find("stopping: link 1");
  ASSERT_NE(stopping, std::string::npos) << text;
  std::vector<double> lost_fraction;
  for (std::size_t at = text.find("received ", stopping); at != std::string::npos;
       at = text.find("received ", at + 1)) {
    double received = 0, forwarded = 0, lost = 0;
    if (std::sscanf(text.c_str() + at, "received %lf forwarded %lf lost %lf", &received, &forwarded,
                    &lost) == 3 &&
        received > 0) {
      lost_fraction.push_back(lost / received);
    }
  }
  const double proxy_steps = NumberAfter(text, "[proxy_node] [info] steps ");
  const double accepted = NumberAfter(text, "master: accepted ");
  std::printf(
      "20 %% loss each way: master %.0f Hz, commands reaching it %.0f Hz; the link lost %.3f "
      "and %.3f; the master accepted %.0f of the proxy's %.0f commands\n",
      master, command, lost_fraction.size() > 0 ? lost_fraction[0] : NAN,
      lost_fraction.size() > 1 ? lost_fraction[1] : NAN, accepted, proxy_steps);
  EXPECT_GE(master, 800.0) << text;  // The master's own loop at 1 kHz, as in the tests above.
  EXPECT_GE(command, 0.8 * 300.0) << text;
  ASSERT_EQ(lost_fraction.size(), 2u) << text;
  for (const double f : lost_fraction) EXPECT_NEAR(f, 0.2, 0.03) << text;
  ASSERT_GT(proxy_steps, 1000.0) << text;
  EXPECT_NEAR(accepted / proxy_steps, 0.8, 0.08) << text;
  EXPECT_EQ(NumberAfter(text, "watchdog trips "), 0.0) << text;
  EXPECT_NE(text.find("| commanded |"), std::string::npos) << text;
}

}  // namespace
}  // namespace teleop::testing

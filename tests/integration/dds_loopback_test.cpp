// Multi-process loopback tests: master_node, proxy_node, slave_node and teleop as real processes
// over real Fast DDS. Every test has its own domain and namespace (derived from the pid), is
// bounded in time, and is run twice: UDP only (the default) and shared memory + UDP.
#include "process.hpp"

#include <teleop/config/config.hpp>
#include <teleop/core/engine.hpp>
#include <teleop/core/master_plant.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/recording/trajectory.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/sim/operator.hpp>

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

namespace teleop::testing {
namespace {

using namespace teleop_msgs::msg;

/// Domain and namespace unique to this test process (ctest runs each test in its own process).
config::DdsConfig UniqueDds(bool udp_only, int offset = 0) {
  config::DdsConfig d;
  d.domain = 20 + static_cast<int>((getpid() + offset) % 200);
  d.name_space = "it" + std::to_string(getpid()) + "_" + std::to_string(offset);
  d.udp_only = udp_only;
  return d;
}

std::string Yaml(const config::DdsConfig& d, const std::string& operator_yaml,
                 const std::string& trajectory_yaml, const std::string& extra = "") {
  return "engine:\n"
         "  coupling: {stiffness: 100.0, damping: 0.35}\n"
         "  admittance: {velocity_scale: 1.0, speed_gain: 5.0, speed_filter_cutoff: 20.0}\n"
         "  switch_ramp_time: 0.1\n"
         "  max_step: 0.01\n"
         "master_plant: {mass: 0.06, damping: 0.5}\n"
         "fixture: {kind: passive, speed_guidance: true}\n" +
         trajectory_yaml + operator_yaml + "dds: {domain: " + std::to_string(d.domain) +
         ", namespace: " + d.name_space + ", udp_only: " + (d.udp_only ? "true" : "false") +
         "}\n"
         "master: {rate_hz: 1000.0, watchdog_ms: 20.0, fade_ms: 10.0, force_limit: 3.3, stale_ms: "
         "50.0}\n"
         "proxy: {master_timeout_ms: 50.0}\n" +
         extra;
}
const char* kLine =
    "trajectory:\n"
    "  curve: {type: line, start: [-10.0, 0.0, 0.0], end: [10.0, 0.0, 0.0]}\n"
    "  speed: {type: constant, speed: 0.1}\n"
    "  guidance: {correction_gain: 200.0, window_length: 0.0}\n";
const char* kCircle =
    "trajectory:\n"
    "  curve: {type: circle, centre: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], radius: 0.1, "
    "reference: [1.0, 0.0, 0.0]}\n"
    "  speed: {type: cosine, mean: 0.21, amplitude: 0.2}\n"
    "  guidance: {correction_gain: 200.0, window_length: 0.05}\n"
    "initial_position: [0.1, 0.0, 0.0]\n";
const char* kStepOperator = "operator: {type: step, step_force: [0.4, 0.0, 0.0]}\n";
const char* kTrackingOperator =
    "operator: {type: tracking, hand_stiffness: 50.0, hand_damping: 2.0, lead_time: 0.05}\n";

std::vector<std::string> NodeArgs(const std::string& config) { return {"--config", config}; }

std::unique_ptr<Process> StartNode(const std::string& name, const std::string& config,
                                   const std::string& tag) {
  return std::make_unique<Process>(
      BinDir() + "/" + name, NodeArgs(config),
      "/tmp/teleop_it_" + std::to_string(getpid()) + "_" + tag + ".log");
}

/// Records what the test participant receives.
struct Recorder {
  struct MasterSample {
    std::int64_t rx_ns;
    MasterState msg;
  };
  explicit Recorder(const config::DdsConfig& d) : participant(d, "teleop_test") {
    master = participant.MakeReader<MasterState>([this](const MasterState& m) {
      std::lock_guard<std::mutex> lock(mutex);
      masters.push_back({rt::MonotonicNs(), m});
    });
    proxy = participant.MakeReader<ProxyState>([this](const ProxyState& p) {
      std::lock_guard<std::mutex> lock(mutex);
      proxies.push_back(p);
    });
    command = participant.MakeReader<ForceCommand>([this](const ForceCommand& c) {
      std::lock_guard<std::mutex> lock(mutex);
      commands.push_back(c);
    });
  }
  ~Recorder() {
    command.reset();
    proxy.reset();
    master.reset();
  }
  std::vector<ForceCommand> Commands() {
    std::lock_guard<std::mutex> lock(mutex);
    return commands;
  }
  std::vector<MasterSample> Masters() {
    std::lock_guard<std::mutex> lock(mutex);
    return masters;
  }
  std::vector<ProxyState> Proxies() {
    std::lock_guard<std::mutex> lock(mutex);
    return proxies;
  }
  /// Waits until `pred(latest master state)` holds; false on timeout.
  template <typename Pred>
  bool WaitMaster(Pred pred, double timeout_s) {
    const std::int64_t until = rt::MonotonicNs() + static_cast<std::int64_t>(timeout_s * 1e9);
    while (rt::MonotonicNs() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (!masters.empty() && pred(masters.back().msg)) return true;
      }
      SleepS(0.005);
    }
    return false;
  }
  dds::Participant participant;
  std::mutex mutex;
  std::vector<MasterSample> masters;
  std::vector<ProxyState> proxies;
  std::vector<ForceCommand> commands;
  std::unique_ptr<dds::Reader<MasterState>> master;
  std::unique_ptr<dds::Reader<ProxyState>> proxy;
  std::unique_ptr<dds::Reader<ForceCommand>> command;
};

bool Commanded(const MasterState& m) {
  return m.status() == static_cast<std::uint8_t>(dds::MasterStatus::kCommanded);
}

class Loopback : public ::testing::TestWithParam<bool> {
 protected:
  void TearDown() override { CleanSharedMemory(); }
  bool udp_only() const { return GetParam(); }
};

// The in-process reference of the same scenario: the same core functions, a force command that
// acts one sample after the state it was computed from (what the DDS loop does on one host).
/// The same scenario in one process with ideal timing: every command is rendered on the very next
/// master cycle, every period exactly 1/rate_hz.
std::vector<core::Vec3> ReferenceRun(const config::TeleopConfig& cfg, int samples) {
  auto field = recording::BuildGuidanceField(cfg.trajectory);
  sim::ScriptedOperator hand(cfg.op, field);
  core::MasterPlantState plant;
  plant.position = cfg.initial_master_position;
  core::EngineState engine;
  core::ResetEngine(engine, plant.position, cfg.fixture);
  const double dt = 1.0 / cfg.master.rate_hz;
  core::EngineInput in;
  in.master_position = plant.position;
  in.dt = dt;
  core::Vec3 force = core::StepEngine(cfg.engine, *field, cfg.fixture, engine, in).force_on_master;
  std::vector<core::Vec3> x;
  for (int j = 0; j < samples; ++j) {
    x.push_back(plant.position);
    sim::OperatorInput op;
    op.time = j * dt;
    op.master_position = plant.position;
    op.master_velocity = plant.velocity;
    core::StepMasterPlant(cfg.master_plant, plant, force + hand.HandForce(op), dt);
    in.master_position = plant.position;
    in.master_velocity = plant.velocity;
    force = core::StepEngine(cfg.engine, *field, cfg.fixture, engine, in).force_on_master;
  }
  return x;
}

TEST_P(Loopback, StepResponseMatchesInProcessSimulation) {
  const config::DdsConfig d = UniqueDds(udp_only());
  // The step comes 0.5 s after the loop closes: until then the device rests at its initial
  // position, so the proxy's engine is in its reset state and the replay below can start from any
  // command the recorder caught in that time, however late it matched.
  // Parts 1 and 2 replay the plant and the engine alone, exactly: the passivity layer between
  // them (docs/passivity.md) is left out here and tested over a delayed network in delay_test.
  const std::string path = WriteTempFile(
      "step.yaml", Yaml(d, "operator: {type: step, step_force: [0.4, 0.0, 0.0], step_at: 0.5}\n",
                        kLine, "passivity: {enabled: false}\n"));
  const config::TeleopConfig cfg = config::LoadConfigFile(path);
  Recorder rec(d);
  auto proxy = StartNode("proxy_node", path, "step_proxy");
  SleepS(0.3);
  auto master = StartNode("master_node", path, "step_master");
  ASSERT_TRUE(rec.WaitMaster(Commanded, 10.0)) << master->Log() << proxy->Log();
  SleepS(1.7);
  master->Signal(SIGTERM);
  proxy->Signal(SIGTERM);
  ASSERT_TRUE(master->Wait(5.0));
  ASSERT_TRUE(proxy->Wait(5.0));
  EXPECT_EQ(master->ExitCode(), 0) << master->Log();
  EXPECT_EQ(proxy->ExitCode(), 0) << proxy->Log();

  const auto samples = rec.Masters();
  const auto commands = rec.Commands();
  std::map<std::uint64_t, std::size_t> state_at;  // master seq -> index in samples
  for (std::size_t i = 0; i < samples.size(); ++i) state_at[samples[i].msg.seq()] = i;
  std::size_t first = samples.size();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (Commanded(samples[i].msg)) {
      first = i;
      break;
    }
  }
  ASSERT_LT(first, samples.size());

  // 1. The master side, replayed exactly: from each recorded state the core's plant under the
  // force the master says it rendered plus the hand force it reports (the simulated operator's),
  // over the time between the stamps, gives the next recorded state. Proves the device loop is
  // eq. 10 at the stamps' times.
  {
    double worst = 0.0;
    int replayed = 0;
    for (std::size_t i = first; i + 1 < samples.size(); ++i) {
      const MasterState& a = samples[i].msg;
      const MasterState& b = samples[i + 1].msg;
      if (b.seq() != a.seq() + 1) continue;  // A state the recorder missed.
      core::MasterPlantState plant;
      plant.position = dds::ToVec3(a.position());
      plant.velocity = dds::ToVec3(a.velocity());
      const double dt = std::min(0.1, static_cast<double>(b.stamp_ns() - a.stamp_ns()) * 1e-9);
      core::StepMasterPlant(cfg.master_plant, plant,
                            dds::ToVec3(a.applied_force()) + dds::ToVec3(a.hand_force()), dt);
      worst = std::max(worst, (plant.position - dds::ToVec3(b.position())).norm());
      ++replayed;
    }
    EXPECT_GT(replayed, 300);  // 1.7 s at >= 300 Hz, less what the recorder missed.
    EXPECT_LT(worst, 1e-12) << "master plant replay, m";
    // The hand is the scripted step: 0 until step_at after the loop closed, then 0.4 N.
    EXPECT_EQ(dds::ToVec3(samples.back().msg.hand_force()), core::Vec3(0.4, 0.0, 0.0));
  }

  // 2. The proxy side, replayed exactly: the core's engine stepped on the recorded master states
  // the proxy answered, with dt from their stamps as the proxy does, gives the recorded commands.
  {
    auto field = recording::BuildGuidanceField(cfg.trajectory);
    core::EngineState engine;
    double worst = 0.0;
    int replayed = 0;
    std::int64_t previous_stamp = 0;
    for (const ForceCommand& c : commands) {
      const auto found = state_at.find(c.master_seq());
      if (found == state_at.end()) {
        if (!engine.initialised) continue;  // Before the recorder matched.
        break;                              // The recorder missed a state: stop replaying.
      }
      const MasterState& m = samples[found->second].msg;
      core::EngineInput in;
      in.master_position = dds::ToVec3(m.position());
      in.master_velocity = dds::ToVec3(m.velocity());
      if (!engine.initialised) {
        // Until the step the device rests at its initial position, so the proxy's engine is in
        // its reset state there: the replay can start at any such command.
        if (in.master_position != cfg.initial_master_position ||
            in.master_velocity != core::Vec3::Zero()) {
          continue;
        }
        core::ResetEngine(engine, in.master_position, cfg.fixture);
        in.dt = 1.0 / cfg.master.rate_hz;
      } else {
        in.dt = std::clamp(static_cast<double>(m.stamp_ns() - previous_stamp) * 1e-9, 0.0,
                           cfg.engine.max_step);
      }
      previous_stamp = m.stamp_ns();
      const core::Vec3 force =
          core::StepEngine(cfg.engine, *field, cfg.fixture, engine, in).force_on_master;
      worst = std::max(worst, (force - dds::ToVec3(c.force())).norm());
      ++replayed;
    }
    // Up to the first state the recorder missed: at least 0.1 s of commands.
    EXPECT_GT(replayed, 100);
    EXPECT_LT(worst, 1e-12) << "engine replay, N";
  }

  // 3. Against the same scenario with ideal timing (every period 1 ms, every command rendered on
  // the next cycle). The device evolves in real time, so wake-up jitter (1-2 ms at p99 on this VM)
  // and commands that miss their cycle move the trajectory away from the ideal one; parts 1 and 2
  // are the exact checks, and the supervised loop with ideal timing is the reference exactly,
  // with jittered and lossy links within 5 % of the travel, in lockstep
  // (Lockstep.StepResponse* in tests/sim/lockstep_test.cpp). Here, the effect of a machine's
  // timing: within 50 % of the travel, while a broken loop (no coupling, wrong sign) is off by
  // more than the travel itself. Measured: 0.2-0.7 % on this VM busy with builds (up to 5 % of
  // the cycles rendering a late command), 6-13 % with two DDS loops in parallel, 14 % at load ~14
  // (39 % of the cycles late). At load ~17 the loop went unstable (error 6x the travel): the
  // simulated device integrates a stall of up to 0.1 s in one step with the force held, beyond
  // the coupling's stability limit (omega dt > 2 for K_r 100 N/m, m 0.06 kg from dt ~ 50 ms).
  // Both runs are aligned at the cycle where the hand's step starts (the first one 0.5 s after the
  // loop closed); before it everything rests.
  const int n = 1500;  // 1.5 s after the loop closed, the step at 0.5 s.
  const std::vector<core::Vec3> ref = ReferenceRun(cfg, n);
  int step_cycle = 0;  // First reference cycle whose hand time (j dt, as ReferenceRun) is past it.
  while (step_cycle * (1.0 / cfg.master.rate_hz) < cfg.op.step_at) ++step_cycle;
  std::size_t step_index = samples.size();
  for (std::size_t i = first + 1; i < samples.size(); ++i) {
    if (dds::ToVec3(samples[i].msg.hand_force()) != core::Vec3::Zero()) {
      step_index = i;
      break;
    }
  }
  ASSERT_LT(step_index, samples.size());
  // If the recorder missed the cycles before it, the step began up to that gap earlier: a few ms
  // of a 1 s response (bounded here; the lockstep test aligns exactly).
  ASSERT_LE(samples[step_index].msg.seq() - samples[step_index - 1].msg.seq(), 20u)
      << "the recorder missed the cycles around the step";
  std::map<std::uint64_t, std::uint64_t> answered;  // command seq -> master seq it answers
  for (const ForceCommand& c : commands) answered[c.seq()] = c.master_seq();
  int late = 0, compared = 0;
  double max_error = 0.0, max_travel = 0.0;
  const std::uint64_t step_seq = samples[step_index].msg.seq();
  for (std::size_t i = step_index; i < samples.size(); ++i) {
    const MasterState& s = samples[i].msg;
    const std::uint64_t j = s.seq() - step_seq + static_cast<std::uint64_t>(step_cycle);
    if (j >= static_cast<std::uint64_t>(n)) break;
    const auto a = answered.find(s.last_command_seq());
    if (a == answered.end() || a->second + 1 != s.seq()) ++late;
    max_error = std::max(max_error, (dds::ToVec3(s.position()) - ref[j]).norm());
    max_travel = std::max(max_travel, (ref[j] - ref[step_cycle]).norm());
    ++compared;
  }
  ASSERT_GT(compared, (n - step_cycle) / 5) << "too few master samples received";
  RecordProperty("late_cycles", late);
  RecordProperty("max_error_m", std::to_string(max_error));
  EXPECT_GT(max_travel, 0.05);
  EXPECT_LT(max_error, 0.5 * max_travel) << late << " late cycles; max error " << max_error;
  std::printf(
      "step response: %d of %d cycles rendered a late command; max error %.3g m over "
      "travel %.3g m\n",
      late, compared, max_error, max_travel);
}

TEST_P(Loopback, LateJoiningProxyReceivesTrajectory) {
  const config::DdsConfig d = UniqueDds(udp_only());
  const std::string path = WriteTempFile("late.yaml", Yaml(d, kTrackingOperator, kCircle));
  config::TrajectoryConfig t = config::LoadConfigFile(path).trajectory;
  t.curve.radius = 0.08;
  const unsigned long long revision = static_cast<unsigned long long>(rt::MonotonicNs());
  dds::Participant p(d, "teleop_test");
  auto writer = p.MakeWriter<Trajectory>();
  ASSERT_TRUE(writer->Write(dds::ToMessage(t, revision)));
  SleepS(0.2);
  Recorder rec(d);
  auto proxy = StartNode("proxy_node", path, "late_proxy");
  bool got = false;
  for (int i = 0; i < 500 && !got; ++i) {
    for (const auto& s : rec.Proxies()) got = got || s.trajectory_revision() == revision;
    SleepS(0.01);
  }
  EXPECT_TRUE(got) << proxy->Log();
  proxy->Signal(SIGTERM);
  EXPECT_TRUE(proxy->Wait(5.0));
  EXPECT_NE(proxy->Log().find("trajectory " + std::to_string(revision)), std::string::npos);
  writer.reset();
}

// UDP only: with Fast DDS 2.9's shared-memory transport a SIGKILLed peer can leave a port's lock
// held and stall the survivors' writes for ~1 s (seen in CI; docs/dds.md, "Transports"), which is
// why UDP is the default and killing tests run on it.
TEST(LoopbackUdp, ProxyKilledWatchdogZeroesForceAndRestartHasNoSpike) {
  const config::DdsConfig d = UniqueDds(true);
  // Passivity off: with it, the restarted proxy's zero energy budget holds its copy of the
  // master while the hand moves on, and the drift spring K_r (x_m - x_r) is felt (0.5 N measured
  // in 0.5 s), which is not the reset spike this test is about (docs/passivity.md, not met).
  const std::string path = WriteTempFile(
      "kill.yaml", Yaml(d, kTrackingOperator, kCircle, "passivity: {enabled: false}\n"));
  Recorder rec(d);
  auto proxy = StartNode("proxy_node", path, "kill_proxy1");
  auto master = StartNode("master_node", path, "kill_master");
  ASSERT_TRUE(rec.WaitMaster(Commanded, 10.0)) << master->Log();
  SleepS(1.0);
  const std::int64_t killed = rt::MonotonicNs();
  proxy->Signal(SIGKILL);
  ASSERT_TRUE(proxy->Wait(2.0));
  // watchdog 20 ms + fade 10 ms; 150 ms slack for signal delivery and wake-ups (this 2-core VM
  // stalls processes by tens of ms under load).
  const double bound_s = 0.020 + 0.010 + 0.150;
  ASSERT_TRUE(rec.WaitMaster(
      [](const MasterState& m) {
        return m.status() == static_cast<std::uint8_t>(dds::MasterStatus::kWatchdogZero) &&
               dds::ToVec3(m.applied_force()).norm() == 0.0;
      },
      2.0));
  std::int64_t zero_at = 0;
  for (const auto& s : rec.Masters()) {
    if (s.rx_ns > killed && dds::ToVec3(s.msg.applied_force()).norm() == 0.0) {
      zero_at = s.msg.stamp_ns();
      break;
    }
  }
  ASSERT_GT(zero_at, 0);
  EXPECT_LT(static_cast<double>(zero_at - killed) * 1e-9, bound_s);

  // Restart: guidance resumes and the first 0.5 s after resuming has no spike. The proxy is
  // re-initialised at the master (zero coupling force), so the force grows smoothly from zero;
  // bound: 0.3 N, below the hand's force scale and far below the 3.3 N limit a spike would hit.
  const std::size_t before = rec.Masters().size();
  auto proxy2 = StartNode("proxy_node", path, "kill_proxy2");
  ASSERT_TRUE(rec.WaitMaster(Commanded, 10.0)) << proxy2->Log();
  SleepS(0.5);
  const auto samples = rec.Masters();
  double max_force = 0.0;
  std::int64_t resumed = 0;
  for (std::size_t i = before; i < samples.size(); ++i) {
    if (!Commanded(samples[i].msg)) continue;
    if (resumed == 0) resumed = samples[i].msg.stamp_ns();
    if (samples[i].msg.stamp_ns() - resumed > 500'000'000) break;
    max_force = std::max(max_force, dds::ToVec3(samples[i].msg.applied_force()).norm());
  }
  EXPECT_LT(max_force, 0.3);
  EXPECT_GE(samples.back().msg.watchdog_trips(), 1u);
  bool reset_seen = false;
  for (const auto& s : rec.Proxies()) reset_seen = reset_seen || s.master_resets() >= 1;
  EXPECT_TRUE(reset_seen);
  master->Signal(SIGTERM);
  proxy2->Signal(SIGTERM);
  EXPECT_TRUE(master->Wait(5.0));
  EXPECT_TRUE(proxy2->Wait(5.0));
}

TEST_P(Loopback, ForeignNanAndStaleCommandsAreRejected) {
  const config::DdsConfig d = UniqueDds(udp_only());
  const std::string path = WriteTempFile("foreign.yaml", Yaml(d, kTrackingOperator, kCircle));
  Recorder rec(d);
  auto proxy = StartNode("proxy_node", path, "foreign_proxy");
  auto master = StartNode("master_node", path, "foreign_master");
  ASSERT_TRUE(rec.WaitMaster(Commanded, 10.0)) << master->Log();
  auto writer = rec.participant.MakeWriter<ForceCommand>();
  for (int i = 0; i < 200 && writer->MatchedReaders() == 0; ++i) SleepS(0.01);
  ForceCommand bad;
  bad.source_id(0xBADu);
  for (int i = 1; i <= 100; ++i) {
    bad.seq(static_cast<unsigned long long>(1000 + i));
    if (i % 2 == 0) {
      bad.stamp_ns(rt::MonotonicNs());
      bad.force({NAN, 1.0, INFINITY});
    } else {
      bad.stamp_ns(rt::MonotonicNs() - 1'000'000'000LL);  // 1 s old.
      bad.force({100.0, 0.0, 0.0});
    }
    writer->Write(bad);
    SleepS(0.002);
  }
  SleepS(0.2);
  const auto samples = rec.Masters();
  ASSERT_FALSE(samples.empty());
  const MasterState& last = samples.back().msg;
  EXPECT_GT(last.rejected_non_finite(), 0u);
  EXPECT_GT(last.rejected_stale(), 0u);
  for (const auto& s : samples) {
    ASSERT_TRUE(dds::AllFinite(s.msg.applied_force()));
    ASSERT_LE(dds::ToVec3(s.msg.applied_force()).norm(), 3.3 + 1e-9);
  }
  // The real proxy stayed in control.
  EXPECT_TRUE(Commanded(last));
  writer.reset();
  master->Signal(SIGTERM);
  proxy->Signal(SIGTERM);
  EXPECT_TRUE(master->Wait(5.0));
  EXPECT_TRUE(proxy->Wait(5.0));
}

TEST_P(Loopback, NamespacesAndDomainsDoNotCrossTalk) {
  const config::DdsConfig a = UniqueDds(udp_only(), 0);
  config::DdsConfig other_ns = a;
  other_ns.name_space += "_b";
  config::DdsConfig other_domain = a;
  other_domain.domain = 20 + (a.domain - 20 + 100) % 200;
  const std::string path = WriteTempFile("ns.yaml", Yaml(a, kTrackingOperator, kCircle));
  Recorder same(a), wrong_ns(other_ns), wrong_domain(other_domain);
  auto master = StartNode("master_node", path, "ns_master");
  ASSERT_TRUE(same.WaitMaster([](const MasterState&) { return true; }, 10.0)) << master->Log();
  SleepS(1.0);
  EXPECT_GT(same.Masters().size(), 100u);
  EXPECT_TRUE(wrong_ns.Masters().empty());
  EXPECT_TRUE(wrong_domain.Masters().empty());
  master->Signal(SIGTERM);
  EXPECT_TRUE(master->Wait(5.0));
}

/// Sets the environment variable `name` for the test's life and restores it after.
class ScopedVariable {
 public:
  ScopedVariable(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    setenv(name, value.c_str(), 1);
  }
  void Set(const std::string& value) { setenv(name_, value.c_str(), 1); }
  ~ScopedVariable() {
    if (old_) {
      setenv(name_, old_->c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }
  ScopedVariable(const ScopedVariable&) = delete;
  ScopedVariable& operator=(const ScopedVariable&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

// ROS_STATIC_PEERS (docs/deployment.md, "Static peers"): discovery by unicast to the listed
// addresses only. On loopback with multicast on, a master and a recorder that list an address
// where neither listens never meet (so nothing goes by multicast); a recorder that lists the
// master's address finds it. A list that is not IPv4 addresses, or one beside
// ROS_DISCOVERY_SERVER, is refused naming the variable.
TEST(StaticPeers, OnlyTheListedAddressesAreAskedAndBadListsAreRefused) {
  const config::DdsConfig d = UniqueDds(true);
  const std::string path = WriteTempFile("peers.yaml", Yaml(d, kTrackingOperator, kCircle));
  ScopedVariable interface("TELEOP_DDS_INTERFACE", "127.0.0.1");
  ScopedVariable peers("ROS_STATIC_PEERS", "127.0.0.2");  // Nobody listens there.
  auto master = StartNode("master_node", path, "peers_master");
  peers.Set("127.0.0.3");
  {
    Recorder elsewhere(d);
    EXPECT_FALSE(elsewhere.WaitMaster([](const MasterState&) { return true; }, 3.0))
        << "found without being listed\n"
        << master->Log();
  }
  peers.Set("127.0.0.3;127.0.0.1");
  {
    Recorder listed(d);
    EXPECT_TRUE(listed.WaitMaster([](const MasterState&) { return true; }, 10.0)) << master->Log();
  }
  master->Signal(SIGTERM);
  EXPECT_TRUE(master->Wait(5.0));

  auto refused = [&](const std::string& expected) {
    try {
      dds::Participant participant(d, "teleop_test");
      ADD_FAILURE() << "accepted; expected: " << expected;
    } catch (const std::exception& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
  };
  peers.Set("127.0.0.1;lab.local");
  refused(
      "ROS_STATIC_PEERS: expected IPv4 addresses separated by ';', found 'lab.local' in "
      "'127.0.0.1;lab.local'");
  peers.Set(";");
  refused("ROS_STATIC_PEERS: expected at least one IPv4 address, found ';'");
  peers.Set("127.0.0.1");
  ScopedVariable servers("ROS_DISCOVERY_SERVER", "127.0.0.1:11811");
  refused("ROS_STATIC_PEERS: expected unset with ROS_DISCOVERY_SERVER");
}

TEST_P(Loopback, XmlProfileOverridesTheQosOfTheCode) {
  // A reader profile that asks for RELIABLE force commands, which the proxy's BEST_EFFORT writer
  // cannot offer: with the profile loaded the master never matches the proxy and stays waiting;
  // without it the loop closes. This shows the FASTRTPS_DEFAULT_PROFILES_FILE override is read.
  const config::DdsConfig d = UniqueDds(udp_only());
  const std::string path = WriteTempFile("xml.yaml", Yaml(d, kStepOperator, kLine));
  const std::string profile =
      WriteTempFile("profiles.xml",
                    "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
                    "<profiles xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n"
                    "  <data_reader profile_name=\"force_command_reader\">\n"
                    "    <qos><reliability><kind>RELIABLE</kind></reliability></qos>\n"
                    "  </data_reader>\n"
                    "</profiles>\n");
  Recorder rec(d);
  auto proxy = StartNode("proxy_node", path, "xml_proxy");
  setenv("FASTRTPS_DEFAULT_PROFILES_FILE", profile.c_str(), 1);
  auto master = StartNode("master_node", path, "xml_master");
  unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  ASSERT_TRUE(rec.WaitMaster([](const MasterState&) { return true; }, 10.0)) << master->Log();
  EXPECT_FALSE(rec.WaitMaster(Commanded, 2.0)) << "the profile was not applied";
  master->Signal(SIGTERM);
  ASSERT_TRUE(master->Wait(5.0));
  auto plain = StartNode("master_node", path, "xml_master_plain");
  EXPECT_TRUE(rec.WaitMaster(Commanded, 10.0)) << plain->Log() << proxy->Log();
  plain->Signal(SIGTERM);
  proxy->Signal(SIGTERM);
  ASSERT_TRUE(plain->Wait(5.0));
  ASSERT_TRUE(proxy->Wait(5.0));
}

INSTANTIATE_TEST_SUITE_P(Transports, Loopback, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? "UdpOnly" : "SharedMemory";
                         });

// --- Bad configuration and command lines ----------------------------------------------------
struct RunResult {
  int code;
  std::string log;
};
RunResult RunTool(const std::string& program, const std::vector<std::string>& args) {
  Process p(BinDir() + "/" + program, args,
            "/tmp/teleop_it_" + std::to_string(getpid()) + "_cli.log");
  EXPECT_TRUE(p.Wait(15.0));
  return {p.ExitCode(), p.Log()};
}

TEST(BadConfiguration, NodesRejectBadFilesAndArguments) {
  for (const char* node : {"master_node", "proxy_node", "slave_node"}) {
    const RunResult missing = RunTool(node, {"--config", "/nonexistent.yaml"});
    EXPECT_EQ(missing.code, 2) << node << missing.log;
    EXPECT_NE(missing.log.find("nonexistent"), std::string::npos) << missing.log;

    const std::string bad = WriteTempFile("bad.yaml", "master: {watchdog_ms: -5, bogus_key: 1}\n");
    const RunResult invalid = RunTool(node, {"--config", bad});
    EXPECT_EQ(invalid.code, 2) << node << invalid.log;
    EXPECT_NE(invalid.log.find("bogus_key"), std::string::npos) << invalid.log;

    const RunResult domain = RunTool(node, {"--domain", "999"});
    EXPECT_NE(domain.code, 0) << node << domain.log;

    const RunResult ns = RunTool(node, {"--namespace", "bad/ns/"});
    EXPECT_EQ(ns.code, 2) << node << ns.log;
    EXPECT_NE(ns.log.find("namespace"), std::string::npos) << ns.log;

    const RunResult both = RunTool(node, {"--udp-only", "--shared-memory"});
    EXPECT_EQ(both.code, 2) << node << both.log;
    EXPECT_NE(both.log.find("excludes"), std::string::npos) << both.log;
  }
}

TEST(BadConfiguration, TeleopCommandsRejectBadInput) {
  EXPECT_NE(RunTool("teleop", {"launch", "/nonexistent.yaml", "--duration", "1"}).code, 0);
  const RunResult kind = RunTool("teleop", {"fixture", "sideways", "--domain", "231"});
  EXPECT_NE(kind.code, 0);
  EXPECT_NE(kind.log.find("sideways"), std::string::npos) << kind.log;
  EXPECT_NE(RunTool("teleop", {"echo", "no_such_topic", "--count", "1"}).code, 0);
  // Nobody listening: a clear failure, not a silent success.
  const RunResult lonely = RunTool("teleop", {"fixture", "active", "--domain", "231", "--namespace",
                                              "nobody" + std::to_string(getpid())});
  EXPECT_EQ(lonely.code, 1) << lonely.log;
}

}  // namespace
}  // namespace teleop::testing

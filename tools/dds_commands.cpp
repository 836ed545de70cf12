// `teleop launch|fixture|trajectory|slave-scale|echo|status`: run (launch_command.cpp) and steer
// the distributed system over DDS.
#include "cli_checks.hpp"
#include "commands.hpp"
#include "dds_options.hpp"
#include "launch.hpp"
#include "monitor.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/link_node/wire.hpp>
#include <teleop/recording/trajectory.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/rt/signals.hpp>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace teleop::tools {

namespace {

using namespace teleop_msgs::msg;

template <typename Msg>
int PublishOnce(const config::DdsConfig& dds_cfg, const Msg& msg, const char* what, double wait_s) {
  dds::Participant participant(dds_cfg, "teleop_cli");
  auto writer = participant.MakeWriter<Msg>();
  const std::int64_t until = rt::MonotonicNs() + static_cast<std::int64_t>(wait_s * 1e9);
  while (writer->MatchedReaders() == 0 && rt::MonotonicNs() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Give the other subscribers (the proxy and the launcher's relay) time to match too: until no
  // new one matched for 0.5 s (with DDS Security each is a handshake of its own), at most until
  // `wait_s` after the first.
  if (writer->MatchedReaders() > 0) {
    const std::int64_t last = rt::MonotonicNs() + static_cast<std::int64_t>(wait_s * 1e9);
    int seen = writer->MatchedReaders();
    std::int64_t changed = rt::MonotonicNs();
    while (rt::MonotonicNs() - changed < 500'000'000 && rt::MonotonicNs() < last) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (writer->MatchedReaders() != seen) {
        seen = writer->MatchedReaders();
        changed = rt::MonotonicNs();
      }
    }
  }
  const int readers = writer->MatchedReaders();
  if (readers == 0) {
    std::cerr << "teleop: no subscriber of " << what << " on " << Describe(dds_cfg) << " within "
              << wait_s << " s: is the system running (teleop launch)?"
              << (dds_cfg.security_dir.empty() ? " (a secure system needs --secure DIR)"
                                               : " (one launched with --insecure needs --insecure)")
              << "\n";
    return 1;
  }
  writer->Write(msg);
  // A reliable sample lost before the reader matched is resent at the writer's next heartbeat
  // (Fast DDS: every 3 s), so the wait covers more than one heartbeat period; it ends at the ack.
  constexpr double kAckTimeoutS = 10.0;
  const bool acked = writer->WaitForAcknowledgments(kAckTimeoutS);
  std::cerr << "teleop: " << what << " published to " << readers << " subscriber(s) on "
            << Describe(dds_cfg) << (acked ? ", acknowledged" : ", NOT acknowledged within 10 s")
            << "\n";
  writer.reset();
  return acked ? 0 : 1;
}

std::string Format(const MasterState& m) {
  std::ostringstream o;
  o << "seq " << m.seq() << " stamp " << m.stamp_ns() << " pos " << Vec(m.position()) << " vel "
    << Vec(m.velocity()) << " force " << Vec(m.applied_force()) << " status "
    << dds::ToString(static_cast<dds::MasterStatus>(m.status())) << " rtt_ms "
    << m.round_trip_ns() * 1e-6 << " accepted " << m.commands_accepted()
    << " rejected nf/ooo/stale/foreign " << m.rejected_non_finite() << "/"
    << m.rejected_out_of_order() << "/" << m.rejected_stale() << "/" << m.rejected_foreign()
    << " energy epoch " << m.energy_epoch() << " in/out " << m.energy_in() << "/" << m.energy_out()
    << " W_M " << m.passivity_budget() << " alpha " << m.passivity_damping()
    << (m.passivity_alarm() ? " PASSIVITY ALARM" : "") << " clock(proxy) "
    << monitor_detail::ClockText(m.clock_source_id(), m.clock_offset_ns(), m.clock_delay_ns(),
                                 m.clock_uncertainty_ns());
  return o.str();
}
std::string Format(const ForceCommand& c) {
  std::ostringstream o;
  o << "seq " << c.seq() << " stamp " << c.stamp_ns() << " master_seq " << c.master_seq()
    << " master_stamp " << c.master_stamp_ns() << " master_receive " << c.master_receive_ns()
    << " force " << Vec(c.force()) << " energy epoch " << c.energy_epoch() << " ack "
    << c.energy_ack_epoch() << " in/out " << c.energy_in() << "/" << c.energy_out();
  return o.str();
}
std::string Format(const ProxyState& s) {
  std::ostringstream o;
  core::FixtureKind kind = core::FixtureKind::kPassive;
  const bool known = dds::FixtureFromCode(s.fixture(), kind);
  o << "seq " << s.seq() << " pos " << Vec(s.position()) << " vel " << Vec(s.velocity()) << " s "
    << s.s() << " delta_d " << Vec(s.delta_d()) << " v_d " << s.v_d() << " k_s " << s.k_s()
    << " fixture " << (known ? std::string(core::ToString(kind)) : "?")
    << (s.speed_guidance() ? "+speed" : "") << " status "
    << dds::ToString(static_cast<dds::ProxyStatus>(s.status())) << " traj_rev "
    << s.trajectory_revision() << " resets " << s.master_resets() << " buttons "
    << s.master_buttons() << " slave_force " << Vec(s.slave_force()) << " slaves active/lost "
    << static_cast<int>(s.slaves_active()) << "/" << static_cast<int>(s.slaves_lost())
    << " energy epoch " << s.energy_epoch() << " W_P " << s.passivity_budget() << " drift "
    << s.passivity_drift() << (s.passivity_alarm() ? " PASSIVITY ALARM" : "") << " clock(slave "
    << s.clock_slave_id() << ") "
    << monitor_detail::ClockText(s.clock_slave_id(), s.clock_offset_ns(), s.clock_delay_ns(),
                                 s.clock_uncertainty_ns())
    << " stale master/slaves " << s.master_stale() << "/" << s.slaves_stale() << " slave "
    << s.energy_slave_id() << " channel: epoch " << s.slave_energy_epoch() << " W "
    << s.slave_passivity_budget() << " alpha " << s.slave_passivity_damping()
    << (s.slaves_passivity_alarm() ? " PASSIVITY ALARM (slave channels)" : "") << " guidance tank "
    << s.guidance_tank_energy() << " J P_g " << s.guidance_power() << " W beta "
    << s.guidance_tank_scale();
  return o.str();
}
std::string Format(const SlaveState& s) {
  std::ostringstream o;
  o << "slave " << s.slave_id() << " seq " << s.seq() << " pos " << Vec(s.position()) << " vel "
    << Vec(s.velocity()) << " contact " << Vec(s.contact_force()) << " target " << Vec(s.target())
    << " force_on_proxy " << Vec(s.force_on_proxy()) << " scale " << Vec(s.scale()) << " status "
    << dds::ToString(static_cast<dds::SlaveStatus>(s.status())) << " flags "
    << static_cast<int>(s.flags()) << " clock(proxy) "
    << monitor_detail::ClockText(s.proxy_source_id(), s.clock_offset_ns(), s.clock_delay_ns(),
                                 s.clock_uncertainty_ns())
    << " stale " << s.proxy_stale() << " energy epoch " << s.energy_epoch() << " W_S "
    << s.passivity_budget() << " drift " << s.passivity_drift()
    << (s.passivity_alarm() ? " PASSIVITY ALARM" : "");
  return o.str();
}
std::string Format(const SlaveCommand& c) {
  std::ostringstream o;
  o << "revision " << c.revision() << " slave " << c.slave_id() << " scale " << Vec(c.scale());
  return o.str();
}
std::string Format(const FixtureCommand& f) {
  std::ostringstream o;
  core::FixtureKind kind = core::FixtureKind::kPassive;
  const bool known = dds::FixtureFromCode(f.fixture(), kind);
  o << "revision " << f.revision() << " fixture "
    << (known ? std::string(core::ToString(kind)) : "?") << " speed_guidance "
    << (f.speed_guidance() ? "on" : "off");
  return o.str();
}
std::string Format(const Trajectory& t) {
  std::ostringstream o;
  o << "revision " << t.revision() << " curve " << t.curve_type() << " (" << t.points().size() / 3
    << " points) speed " << t.speed_type() << " radius " << t.radius() << " mean " << t.mean()
    << " amplitude " << t.amplitude();
  return o.str();
}

std::string Format(const LinkState& s) { return link_node::Describe(s); }
std::string Format(const LinkCommand& c) { return link_node::Describe(c); }
std::string Format(const OperatorInput& c) {
  std::ostringstream o;
  o << "seq " << c.seq() << " stamp " << c.stamp_ns() << " target " << c.target()[0] << " "
    << c.target()[1] << " " << c.target()[2] << " k " << c.stiffness() << " b " << c.damping()
    << (c.active() ? " active" : " released") << (c.clutch() ? " clutch" : "");
  return o.str();
}

template <typename Msg>
int Echo(const config::DdsConfig& dds_cfg, int count, double timeout_s) {
  rt::InstallStopHandlers();
  dds::Participant participant(dds_cfg, "teleop_echo");
  std::mutex mutex;
  std::vector<std::string> lines;
  auto reader = participant.MakeReader<Msg>([&](const Msg& m) {
    std::lock_guard<std::mutex> lock(mutex);
    lines.push_back(Format(m));
  });
  int printed = 0;
  const std::int64_t start = rt::MonotonicNs();
  while (!rt::StopRequested() && (count <= 0 || printed < count)) {
    std::vector<std::string> batch;
    {
      std::lock_guard<std::mutex> lock(mutex);
      batch.swap(lines);
    }
    for (const std::string& line : batch) {
      if (count > 0 && printed >= count) break;
      std::cout << line << "\n";
      ++printed;
    }
    std::cout << std::flush;
    if (timeout_s > 0 && static_cast<double>(rt::MonotonicNs() - start) * 1e-9 > timeout_s) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  reader.reset();
  if (count > 0 && printed < count) {
    std::cerr << "teleop echo: received " << printed << " of " << count << " samples within "
              << timeout_s << " s on " << Describe(dds_cfg) << "\n";
    return 1;
  }
  return 0;
}

int Status(const config::DdsConfig& dds_cfg, double listen_s) {
  dds::Participant participant(dds_cfg, "teleop_status");
  Monitor monitor(participant);
  // The rates are measured from the first master sample on: discovery, and with DDS Security the
  // handshake with every node, take from tens of ms to seconds before anything arrives.
  const std::int64_t start = rt::MonotonicNs();
  const std::int64_t until = start + static_cast<std::int64_t>((listen_s + 10.0) * 1e9);
  while (monitor.MasterCount() == 0 && rt::MonotonicNs() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  monitor.StatusLine(listen_s);  // Starts the measured window.
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(listen_s * 1000)));
  std::string line = monitor.StatusLine(listen_s);
  std::cout << Describe(dds_cfg) << ":\n" << line << "\n";
  // Nodes present = their stream arrives.
  const bool any = monitor.MasterCount() > 0;
  std::cout << monitor.Report(static_cast<double>(rt::MonotonicNs() - start) * 1e-9);
  return any ? 0 : 1;
}

}  // namespace

void RegisterDdsCommands(CLI::App& app, int& exit_code) {
  // launch
  {
    auto* cmd = app.add_subcommand(
        "launch",
        "Start master, proxy and slave nodes from one YAML file (DDS Security on, with the "
        "keystore kept for the domain and namespace, unless --insecure)");
    auto config = std::make_shared<std::string>();
    auto options = std::make_shared<DdsOptions>();
    auto duration = std::make_shared<double>(0.0);
    auto record_csv = std::make_shared<std::string>();
    auto realtime = std::make_shared<bool>(false);
    cmd->add_option("config", *config, "Configuration file (default config/demo.yaml)");
    cmd->add_flag("--realtime", *realtime,
                  "SCHED_FIFO, mlockall and CPUs of the `realtime` section for every node, when "
                  "the system allows it (docs/realtime.md)");
    auto one_process = std::make_shared<bool>(false);
    cmd->add_flag("--one-process", *one_process,
                  "run the master, the proxy and every slave in one setup_node process (each "
                  "its own participant and thread; Fast DDS delivers between them in-process: "
                  "under half the CPU and the round trip of three processes; docs/deployment.md)");
    options->Add(cmd, false);
    cmd->add_option("--duration", *duration, "Stop after this many seconds (0: until Ctrl-C)")
        ->check(Duration());
    cmd->add_option("--record-csv", *record_csv,
                    "Write every master, proxy and slave sample received to this CSV file "
                    "(tools/plot_slave.py plots it)");
    cmd->callback([=, &exit_code] {
      exit_code = Launch(*config, *options, *duration, *record_csv, *realtime, *one_process);
    });
  }
  // fixture
  {
    auto* cmd = app.add_subcommand("fixture", "Select the fixture of the running proxy");
    auto kind = std::make_shared<std::string>();
    auto speed = std::make_shared<std::string>("on");
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("kind", *kind, "freehand | direct_active | active | passive")->required();
    cmd->add_option("--speed-guidance", *speed, "on | off")->check(CLI::IsMember({"on", "off"}));
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] {
      core::FixtureSelection selection;
      if (!core::ParseFixtureKind(*kind, selection.kind)) {
        throw config::ConfigError(
            "fixture: expected freehand, direct_active, active or passive, found '" + *kind + "'");
      }
      selection.speed_guidance = *speed == "on";
      const auto msg =
          dds::ToMessage(selection, static_cast<unsigned long long>(rt::MonotonicNs()));
      exit_code = PublishOnce(options->Resolve(), msg, "fixture command", 5.0);
    });
  }
  // trajectory
  {
    auto* cmd = app.add_subcommand("trajectory", "Publish the trajectory section of a YAML file");
    auto file = std::make_shared<std::string>();
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("file", *file, "YAML file with a trajectory section")
        ->required()
        ->check(CLI::ExistingFile);
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] {
      const config::TeleopConfig loaded = config::LoadConfigFile(*file);
      // A recording is read and converted here (the wire carries its polyline and sampled speed);
      // the field is built as the proxy will build it, so a bad trajectory is refused before it
      // is published.
      const core::TrajectorySpec spec = recording::ResolveRecording(loaded.trajectory);
      core::BuildGuidanceField(spec);
      const auto msg = dds::ToMessage(spec, static_cast<unsigned long long>(rt::MonotonicNs()));
      exit_code = PublishOnce(options->Resolve(), msg, "trajectory", 5.0);
    });
  }
  // slave-scale
  {
    auto* cmd = app.add_subcommand(
        "slave-scale", "Change the motion scale of running slaves (re-anchored: nothing jumps)");
    auto factors = std::make_shared<std::vector<double>>();
    auto slave_id = std::make_shared<int>(0);
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("scale", *factors, "One factor for every axis, or three (x y z); each > 0")
        ->required()
        ->expected(1, 3)
        ->check(Finite(0.0, 100.0, "", true));
    cmd->add_option("--slave-id", *slave_id, "The slave addressed (default 0: every slave)")
        ->check(CLI::NonNegativeNumber);
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] {
      if (factors->size() != 1 && factors->size() != 3) {
        throw config::ConfigError("slave-scale: expected 1 or 3 factors, found " +
                                  std::to_string(factors->size()));
      }
      core::Vec3 scale = factors->size() == 1
                             ? core::Vec3::Constant((*factors)[0])
                             : core::Vec3((*factors)[0], (*factors)[1], (*factors)[2]);
      if (!scale.allFinite() || scale.minCoeff() <= 0.0) {
        throw config::ConfigError("slave-scale: expected finite factors > 0, found " +
                                  core::FormatVector(scale));
      }
      if (!options->config_path.empty() && *slave_id != 0) {
        const config::TeleopConfig loaded = config::LoadConfigFile(options->config_path);
        const bool known =
            std::any_of(loaded.slaves.begin(), loaded.slaves.end(),
                        [&](const config::SlaveConfig& s) { return s.id == *slave_id; });
        if (!known) {
          throw config::ConfigError("slave-scale: --slave-id " + std::to_string(*slave_id) +
                                    ": no entry with this id in `slaves` of " +
                                    options->config_path);
        }
      }
      SlaveCommand msg;
      msg.revision(static_cast<unsigned long long>(rt::MonotonicNs()));
      msg.stamp_ns(rt::MonotonicNs());
      msg.slave_id(static_cast<std::uint32_t>(*slave_id));
      dds::FromVec3(scale, msg.scale());
      exit_code = PublishOnce(options->Resolve(), msg, "slave command", 5.0);
    });
  }
  // echo
  {
    auto* cmd = app.add_subcommand("echo", "Print the samples of a topic");
    auto topic = std::make_shared<std::string>();
    auto count = std::make_shared<int>(0);
    auto timeout = std::make_shared<double>(0.0);
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("topic", *topic,
                    "master_state | force_command | proxy_state | slave_state | fixture_command | "
                    "trajectory | slave_command | link_state | link_command (or master/state, ...)")
        ->required();
    cmd->add_option("--count", *count, "Stop after N samples (0: until Ctrl-C)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--timeout", *timeout, "Give up after this many seconds (0: never)")
        ->check(Duration());
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] {
      dds::TopicId id;
      if (!dds::ParseTopic(*topic, id))
        throw config::ConfigError("echo: unknown topic '" + *topic + "'");
      const config::DdsConfig d = options->Resolve();
      switch (id) {
        case dds::TopicId::kMasterState:
          exit_code = Echo<MasterState>(d, *count, *timeout);
          break;
        case dds::TopicId::kForceCommand:
          exit_code = Echo<ForceCommand>(d, *count, *timeout);
          break;
        case dds::TopicId::kProxyState:
          exit_code = Echo<ProxyState>(d, *count, *timeout);
          break;
        case dds::TopicId::kSlaveState:
          exit_code = Echo<SlaveState>(d, *count, *timeout);
          break;
        case dds::TopicId::kFixtureCommand:
          exit_code = Echo<FixtureCommand>(d, *count, *timeout);
          break;
        case dds::TopicId::kTrajectory:
          exit_code = Echo<Trajectory>(d, *count, *timeout);
          break;
        case dds::TopicId::kSlaveCommand:
          exit_code = Echo<SlaveCommand>(d, *count, *timeout);
          break;
        case dds::TopicId::kLinkState:
          exit_code = Echo<LinkState>(d, *count, *timeout);
          break;
        case dds::TopicId::kLinkCommand:
          exit_code = Echo<LinkCommand>(d, *count, *timeout);
          break;
        case dds::TopicId::kOperatorInput:
          exit_code = Echo<OperatorInput>(d, *count, *timeout);
          break;
      }
    });
  }
  // status
  {
    auto* cmd = app.add_subcommand("status", "Which nodes are present and their rates");
    auto listen = std::make_shared<double>(1.0);
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("--listen", *listen,
                    "Listen this many seconds from the first master sample (waited for at most "
                    "10 s more)")
        ->check(Finite(0.0, 3600.0, "s", true));
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] { exit_code = Status(options->Resolve(), *listen); });
  }
}

}  // namespace teleop::tools

// `teleop ros2-mirror`: mirrors the master's, the proxy's and each slave's state to standard
// ROS 2 types (docs/ros2.md, "Mirrors to standard types"). A process of its own, started by
// `teleop launch` when ros2_mirror.enabled: the DDS callbacks copy the newest state into a slot,
// a timer at ros2_mirror.rate_hz writes pose, twist and wrench of each state that changed.
#include "cli_checks.hpp"
#include "commands.hpp"
#include "dds_options.hpp"
#include "mirror.hpp"

#include <teleop/dds/participant.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/rt/signals.hpp>

#include <StandardMsgsPubSubTypes.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <time.h>

#include <chrono>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

namespace teleop::tools {

namespace {

namespace fdds = eprosima::fastdds::dds;
using namespace mirror;

std::int64_t RealtimeNs() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return t.tv_sec * 1'000'000'000LL + t.tv_nsec;
}

/// The writers of one mirrored part (master, proxy, slave_<id>): ROS 2's default QoS (reliable,
/// volatile, keep last 10), which both reliable and best-effort readers (RViz, ros2 topic echo)
/// match.
class PartWriters {
 public:
  PartWriters(fdds::DomainParticipant* participant, fdds::Publisher* publisher,
              const std::string& name_space, const std::string& part)
      : publisher_(publisher) {
    pose_ = Make<geometry_msgs::msg::dds_::PoseStamped_PubSubType>(participant, name_space, part,
                                                                   "pose");
    twist_ = Make<geometry_msgs::msg::dds_::TwistStamped_PubSubType>(participant, name_space, part,
                                                                     "twist");
    wrench_ = Make<geometry_msgs::msg::dds_::WrenchStamped_PubSubType>(participant, name_space,
                                                                       part, "wrench");
  }
  ~PartWriters() {
    for (fdds::DataWriter* w : {pose_, twist_, wrench_}) publisher_->delete_datawriter(w);
  }
  PartWriters(const PartWriters&) = delete;
  PartWriters& operator=(const PartWriters&) = delete;

  void Write(Mirrored& m) {
    pose_->write(&m.pose);
    twist_->write(&m.twist);
    wrench_->write(&m.wrench);
  }

 private:
  template <typename PubSubType>
  fdds::DataWriter* Make(fdds::DomainParticipant* participant, const std::string& name_space,
                         const std::string& part, const std::string& kind) {
    fdds::TypeSupport type(new PubSubType());
    type.register_type(participant);  // Once per participant; again is OK.
    const std::string name = MirrorTopic(name_space, part, kind);
    fdds::Topic* topic =
        participant->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) throw std::runtime_error("cannot create the mirror topic " + name);
    fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
    qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 10;
    fdds::DataWriter* writer = publisher_->create_datawriter(topic, qos);
    if (writer == nullptr) throw std::runtime_error("cannot create the mirror writer of " + name);
    return writer;
  }

  fdds::Publisher* publisher_;
  fdds::DataWriter* pose_ = nullptr;
  fdds::DataWriter* twist_ = nullptr;
  fdds::DataWriter* wrench_ = nullptr;
};

/// The newest sample of a stream and when it arrived (CLOCK_REALTIME, the stamp ROS tools expect).
template <typename Msg>
struct Newest {
  std::mutex mutex;
  Msg sample;
  std::int64_t received_ns = 0;
  std::uint64_t count = 0;  ///< Samples received; the mirror writes when it grew.
};

struct MirrorArgs {
  DdsOptions dds;
  std::optional<double> rate_hz;
  std::optional<std::string> frame_id;
  double duration = 0.0;
};

int RunMirror(const MirrorArgs& args) {
  config::TeleopConfig cfg;
  if (!args.dds.config_path.empty()) cfg = config::LoadConfigFile(args.dds.config_path);
  config::Ros2MirrorConfig mirror = cfg.ros2_mirror;
  if (args.rate_hz) mirror.rate_hz = *args.rate_hz;
  if (args.frame_id) mirror.frame_id = *args.frame_id;
  const config::DdsConfig dds_cfg = args.dds.Resolve(cfg, args.dds.config_path);
  std::vector<std::string> problems;
  config::AppendRos2MirrorProblems(mirror, problems);  // frame_id (--frame-id).
  if (!problems.empty()) throw config::ConfigError(problems.front());

  rt::InstallStopHandlers();
  // Secure: it reads as a monitor and writes the mirrors from a second, plain participant, so
  // ROS tools without the keystore see them (and nothing else: they cannot match the secure
  // participants, and the mirrors carry no command). The mirrors are then in the clear on the
  // network: what ros2_mirror.enabled asks for (docs/ros2.md, "With DDS Security").
  dds::Participant participant(dds_cfg, "teleop_ros2_mirror",
                               dds::SecurityRole{dds::RoleKind::kMonitor, 0});
  std::unique_ptr<dds::Participant> plain;
  if (!dds_cfg.security_dir.empty()) {
    config::DdsConfig plain_cfg = dds_cfg;
    plain_cfg.security_dir.clear();
    plain = std::make_unique<dds::Participant>(plain_cfg, "teleop_ros2_mirror_out");
  }
  fdds::DomainParticipant* out = plain ? plain->raw() : participant.raw();
  fdds::Publisher* publisher = out->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  if (publisher == nullptr) throw std::runtime_error("cannot create the mirror's publisher");
  const std::string& ns = dds_cfg.name_space;
  {
    PartWriters master_out(out, publisher, ns, "master");
    PartWriters proxy_out(out, publisher, ns, "proxy");
    std::map<std::uint32_t, std::unique_ptr<PartWriters>> slave_out;
    for (const config::SlaveConfig& s : cfg.slaves) {
      slave_out[static_cast<std::uint32_t>(s.id)] =
          std::make_unique<PartWriters>(out, publisher, ns, "slave_" + std::to_string(s.id));
    }

    Newest<teleop_msgs::msg::MasterState> master;
    Newest<teleop_msgs::msg::ProxyState> proxy;
    std::map<std::uint32_t, Newest<teleop_msgs::msg::SlaveState>> slaves;
    for (const auto& [id, writers] : slave_out) slaves[id];  // Fixed set: no insertion later.
    auto keep = [](auto& slot, const auto& m) {
      std::lock_guard<std::mutex> lock(slot.mutex);
      slot.sample = m;
      slot.received_ns = RealtimeNs();
      ++slot.count;
    };
    auto master_in = participant.MakeReader<teleop_msgs::msg::MasterState>(
        [&](const teleop_msgs::msg::MasterState& m) { keep(master, m); });
    auto proxy_in = participant.MakeReader<teleop_msgs::msg::ProxyState>(
        [&](const teleop_msgs::msg::ProxyState& m) { keep(proxy, m); });
    auto slave_in = participant.MakeReader<teleop_msgs::msg::SlaveState>(
        [&](const teleop_msgs::msg::SlaveState& m) {
          const auto it = slaves.find(m.slave_id());
          if (it != slaves.end()) keep(it->second, m);
        });

    std::cerr << "teleop ros2-mirror: " << MirrorTopic(ns, "master", "pose") << ", twist, wrench "
              << "(and proxy, slave_<id>) as geometry_msgs at " << mirror.rate_hz << " Hz, frame '"
              << mirror.frame_id << "'"
              << (plain ? "; secure: it reads as a monitor and writes the mirrors in the clear "
                          "(a plain participant) for ROS tools without the keystore"
                        : "")
              << "\n";
    // Written when the stream has a sample newer than the last one written.
    std::uint64_t master_written = 0, proxy_written = 0;
    std::map<std::uint32_t, std::uint64_t> slave_written;
    auto publish = [&](auto& slot, std::uint64_t& written, auto convert, PartWriters& out) {
      std::optional<Mirrored> m;
      {
        std::lock_guard<std::mutex> lock(slot.mutex);
        if (slot.count == written) return;
        written = slot.count;
        m = convert(slot.sample, mirror.frame_id, slot.received_ns);
      }
      out.Write(*m);
    };
    const auto period = std::chrono::duration<double>(1.0 / mirror.rate_hz);
    auto next = std::chrono::steady_clock::now();
    const auto start = next;
    while (!rt::StopRequested()) {
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
      publish(master, master_written, FromMaster, master_out);
      publish(proxy, proxy_written, FromProxy, proxy_out);
      for (auto& [id, slot] : slaves) publish(slot, slave_written[id], FromSlave, *slave_out[id]);
      if (args.duration > 0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >=
              args.duration) {
        break;
      }
    }
    master_in.reset();
    proxy_in.reset();
    slave_in.reset();
  }
  out->delete_publisher(publisher);
  return 0;
}

}  // namespace

void RegisterMirrorCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<MirrorArgs>();
  auto* cmd = app.add_subcommand(
      "ros2-mirror",
      "Mirror the master, the proxy and each slave to geometry_msgs PoseStamped, TwistStamped "
      "and WrenchStamped (rt/teleop/master/pose, ...) at ros2_mirror.rate_hz, for RViz and ROS "
      "tools without teleop_msgs (docs/ros2.md); `teleop launch` starts it when "
      "ros2_mirror.enabled");
  args->dds.Add(cmd, true);
  cmd->add_option("--rate-hz", args->rate_hz, "Overrides ros2_mirror.rate_hz")
      ->check(Finite(0.1, 500.0, "Hz"));
  cmd->add_option("--frame-id", args->frame_id, "Overrides ros2_mirror.frame_id");
  cmd->add_option("--duration", args->duration, "Stop after this many seconds (0: until Ctrl-C)")
      ->check(Duration());
  cmd->callback([args, &exit_code] { exit_code = RunMirror(*args); });
}

}  // namespace teleop::tools

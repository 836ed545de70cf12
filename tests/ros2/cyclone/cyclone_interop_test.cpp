// Cross-vendor interoperability (docs/ros2.md): a reader of Eclipse Cyclone DDS, typed from
// ros2/teleop_msgs the way rosidl would (teleop_msgs::msg::dds_::MasterState_, @final), receives
// every 1 kHz stream of a `teleop launch` and decodes plausible values; Cyclone writers
// send a FixtureCommand and a Trajectory that the proxy adopts (its ProxyState, read by Cyclone,
// reports their revisions); with ros2_mirror enabled, Cyclone reads the mirrors as standard
// geometry_msgs types (docs/ros2.md, "Mirrors to standard types"). Run inside a private network
// namespace (tools/test.sh).
#include "FixtureCommand_.h"
#include "ForceCommand_.h"
#include "MasterState_.h"
#include "ProxyState_.h"
#include "SlaveState_.h"
#include "StandardMsgs.h"
#include "Trajectory_.h"
#include "process.hpp"

#include <dds/dds.h>
#include <gtest/gtest.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

namespace teleop::testing {
namespace {

std::string Yaml(int domain, const std::string& ns) { return CircleSceneYaml(domain, ns); }

/// A Cyclone DDS participant on `domain` that finds our nodes inside a loopback-only namespace.
dds_entity_t CycloneParticipant(int domain) {
  // Cyclone counts loopback as unable to multicast unless told (the namespace has only lo); the
  // nodes discover by unicast to the loopback ports of participant ids 0..47 (dds/participant.cpp),
  // so Cyclone takes such an id and announces itself to the same ports, every second.
  setenv("CYCLONEDDS_URI",
         "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\" "
         "multicast=\"true\"/></Interfaces></General><Discovery>"
         "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>47"
         "</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>"
         "<SPDPInterval>1s</SPDPInterval></Discovery></Domain></CycloneDDS>",
         0);  // One given outside wins (tracing).
  return dds_create_participant(domain, nullptr, nullptr);
}

/// One 1 kHz stream read by Cyclone: seq, stamp, source and a vector (position or force).
struct Stream {
  std::string topic;
  dds_entity_t reader = 0;
  bool position = false;  ///< The vector is a position (m) on the configured circle.
  std::vector<std::uint64_t> seq;
  std::vector<std::int64_t> stamp_ns;
  std::vector<std::uint32_t> source_id;
  std::vector<double> value;  ///< 3 per sample.
  void (*take)(Stream&) = nullptr;
};

const double* Vector(const teleop_msgs_msg_dds__ForceCommand_& m) { return m.force; }
const double* Vector(const teleop_msgs_msg_dds__ProxyState_& m) { return m.position; }
const double* Vector(const teleop_msgs_msg_dds__SlaveState_& m) { return m.position; }

template <typename T>
Stream Open(dds_entity_t participant, const std::string& topic_name,
            const dds_topic_descriptor_t* descriptor, bool position) {
  Stream stream;
  stream.topic = topic_name;
  stream.position = position;
  const dds_entity_t topic =
      dds_create_topic(participant, descriptor, topic_name.c_str(), nullptr, nullptr);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 256);
  stream.reader = topic > 0 ? dds_create_reader(participant, topic, qos, nullptr) : topic;
  dds_delete_qos(qos);
  stream.take = [](Stream& s) {
    constexpr int kMax = 64;
    void* samples[kMax] = {nullptr};
    dds_sample_info_t infos[kMax];
    const dds_return_t n = dds_take(s.reader, samples, infos, kMax, kMax);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const T& m = *static_cast<const T*>(samples[i]);
      s.seq.push_back(m.seq);
      s.stamp_ns.push_back(m.stamp_ns);
      s.source_id.push_back(m.source_id);
      s.value.insert(s.value.end(), Vector(m), Vector(m) + 3);
    }
    if (n > 0) dds_return_loan(s.reader, samples, n);
  };
  return stream;
}

/// One source, seq and stamps rising, most of the seq span received, plausible vectors.
void CheckStream(const Stream& s, double window_s) {
  ASSERT_GT(s.seq.size(), static_cast<std::size_t>(window_s * 1000.0 / 3.0)) << s.topic;
  EXPECT_NE(s.source_id.front(), 0u) << s.topic;
  for (std::size_t i = 0; i < s.seq.size(); ++i) {
    ASSERT_EQ(s.source_id[i], s.source_id.front()) << s.topic << " sample " << i;
    if (i > 0) {
      ASSERT_GT(s.seq[i], s.seq[i - 1]) << s.topic << " sample " << i;
      ASSERT_GT(s.stamp_ns[i], s.stamp_ns[i - 1]) << s.topic << " sample " << i;
    }
    for (int k = 0; k < 3; ++k) {
      const double v = s.value[3 * i + static_cast<std::size_t>(k)];
      ASSERT_TRUE(std::isfinite(v) && (!s.position || std::abs(v) < 0.5))
          << s.topic << " sample " << i << " [" << k << "] = " << v;
    }
  }
  const double span = static_cast<double>(s.seq.back() - s.seq.front() + 1);
  EXPECT_GT(static_cast<double>(s.seq.size()), 0.5 * span) << s.topic;
  std::cout << "[ CYCLONE ] " << s.topic << ": " << s.seq.size() << " samples of seq span " << span
            << "\n";
}

struct Received {
  std::uint64_t seq;
  std::int64_t stamp_ns;
  std::uint32_t source_id;
  double position[3];
  double velocity[3];
  std::uint32_t commands_accepted;
};

TEST(CycloneInterop, ReaderOfAnotherVendorDecodesEveryStream) {
  CleanSharedMemory();
  const int domain = 35 + static_cast<int>(getpid() % 180);
  const std::string ns = "cyclone" + std::to_string(getpid());
  const std::string tag = "/tmp/teleop_it_" + std::to_string(getpid()) + "_cyclone";
  const std::string config = WriteTempFile("cyclone.yaml", Yaml(domain, ns));

  const dds_entity_t participant = CycloneParticipant(domain);
  ASSERT_GT(participant, 0) << "Cyclone DDS participant: " << dds_strretcode(participant);
  const std::string topic_name = "rt/" + ns + "/teleop/master/state";
  const dds_entity_t topic = dds_create_topic(participant, &teleop_msgs_msg_dds__MasterState__desc,
                                              topic_name.c_str(), nullptr, nullptr);
  ASSERT_GT(topic, 0) << topic_name << ": " << dds_strretcode(topic);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 256);
  const dds_entity_t reader = dds_create_reader(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(reader, 0) << dds_strretcode(reader);
  // The other 1 kHz streams: the proxy's commands and state, the slave's state.
  std::vector<Stream> streams{
      Open<teleop_msgs_msg_dds__ForceCommand_>(participant,
                                               "rt/" + ns + "/teleop/master/force_command",
                                               &teleop_msgs_msg_dds__ForceCommand__desc, false),
      Open<teleop_msgs_msg_dds__ProxyState_>(participant, "rt/" + ns + "/teleop/proxy/state",
                                             &teleop_msgs_msg_dds__ProxyState__desc, true),
      Open<teleop_msgs_msg_dds__SlaveState_>(participant, "rt/" + ns + "/teleop/slave/state",
                                             &teleop_msgs_msg_dds__SlaveState__desc, true)};
  for (const Stream& stream : streams) ASSERT_GT(stream.reader, 0) << stream.topic;

  Process launch(BinDir() + "/teleop", {"launch", config, "--insecure", "--duration", "9"},
                 tag + "_launch.log");
  SleepS(2.5);  // The nodes start and match.
  std::vector<Received> got;
  const double window_s = 3.0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(window_s);
  constexpr int kMax = 64;
  void* samples[kMax];
  dds_sample_info_t infos[kMax];
  while (std::chrono::steady_clock::now() < end) {
    samples[0] = nullptr;  // Loaned by the reader.
    const dds_return_t n = dds_take(reader, samples, infos, kMax, kMax);
    ASSERT_GE(n, 0) << dds_strretcode(n);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* m = static_cast<const teleop_msgs_msg_dds__MasterState_*>(samples[i]);
      Received r{m->seq, m->stamp_ns, m->source_id, {}, {}, m->commands_accepted};
      for (int k = 0; k < 3; ++k) {
        r.position[k] = m->position[k];
        r.velocity[k] = m->velocity[k];
      }
      got.push_back(r);
    }
    if (n > 0) dds_return_loan(reader, samples, n);
    for (Stream& stream : streams) stream.take(stream);
    SleepS(0.002);
  }
  dds_delete(participant);

  // A 1 kHz stream: a third of it is far above anything a loaded machine loses on loopback.
  ASSERT_GT(got.size(), static_cast<std::size_t>(window_s * 1000.0 / 3.0))
      << "samples received in " << window_s << " s\n"
      << launch.Log();
  const std::uint32_t source = got.front().source_id;
  EXPECT_NE(source, 0u);
  std::size_t increasing = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const Received& r = got[i];
    EXPECT_EQ(r.source_id, source) << "sample " << i << ": one master";
    for (int k = 0; k < 3; ++k) {
      // Circle of radius 0.1 m around the origin, the operator tracking it.
      ASSERT_TRUE(std::isfinite(r.position[k]) && std::abs(r.position[k]) < 0.5)
          << "sample " << i << " position[" << k << "] = " << r.position[k];
      ASSERT_TRUE(std::isfinite(r.velocity[k]) && std::abs(r.velocity[k]) < 5.0)
          << "sample " << i << " velocity[" << k << "] = " << r.velocity[k];
    }
    if (i > 0) {
      ASSERT_GT(r.seq, got[i - 1].seq) << "sample " << i;
      ASSERT_GT(r.stamp_ns, got[i - 1].stamp_ns) << "sample " << i;
      increasing += r.commands_accepted > got[i - 1].commands_accepted;
    }
  }
  // Most of the stream arrived (best effort, no gap seen unloaded), and the stamps of
  // consecutive seq are a master period apart on average (1 ms, within a loaded machine's jitter).
  const double span = static_cast<double>(got.back().seq - got.front().seq + 1);
  EXPECT_GT(static_cast<double>(got.size()), 0.5 * span) << got.size() << " of " << span;
  const double period_ms =
      1e-6 * static_cast<double>(got.back().stamp_ns - got.front().stamp_ns) / (span - 1.0);
  std::cout << "[ CYCLONE ] " << got.size() << " samples of seq span " << span << " in " << window_s
            << " s, mean stamp period " << period_ms << " ms\n";
  EXPECT_GT(period_ms, 0.5);
  EXPECT_LT(period_ms, 3.0);
  for (const Stream& stream : streams) CheckStream(stream, window_s);
  // The proxy closes the loop: the master accepts its force commands as the samples go by.
  EXPECT_GT(increasing, got.size() / 4) << "commands_accepted rising between samples";
  // The Cyclone reader does not disturb the launch.
  ASSERT_TRUE(launch.Wait(15.0)) << launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << launch.DescribeExit() << "\n" << launch.Log();
}

std::uint64_t MonotonicNs() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::uint64_t>(t.tv_sec) * 1000000000ull +
         static_cast<std::uint64_t>(t.tv_nsec);
}

TEST(CycloneInterop, CommandsOfAnotherVendorAreAdoptedByTheProxy) {
  CleanSharedMemory();
  const int domain = 35 + static_cast<int>(getpid() % 180);
  const std::string ns = "cyclonew" + std::to_string(getpid());
  const std::string tag = "/tmp/teleop_it_" + std::to_string(getpid()) + "_cyclonew";
  const std::string config = WriteTempFile("cyclonew.yaml", Yaml(domain, ns));
  const dds_entity_t participant = CycloneParticipant(domain);
  ASSERT_GT(participant, 0) << "Cyclone DDS participant: " << dds_strretcode(participant);
  const std::string prefix = "rt/" + ns + "/teleop/";
  const dds_entity_t fixture_topic =
      dds_create_topic(participant, &teleop_msgs_msg_dds__FixtureCommand__desc,
                       (prefix + "fixture/command").c_str(), nullptr, nullptr);
  const dds_entity_t trajectory_topic =
      dds_create_topic(participant, &teleop_msgs_msg_dds__Trajectory__desc,
                       (prefix + "trajectory").c_str(), nullptr, nullptr);
  const dds_entity_t proxy_topic =
      dds_create_topic(participant, &teleop_msgs_msg_dds__ProxyState__desc,
                       (prefix + "proxy/state").c_str(), nullptr, nullptr);
  ASSERT_GT(fixture_topic, 0);
  ASSERT_GT(trajectory_topic, 0);
  ASSERT_GT(proxy_topic, 0);
  // Commands as our CLI sends them: reliable, transient-local (a late proxy still gets them).
  dds_qos_t* command_qos = dds_create_qos();
  dds_qset_reliability(command_qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(command_qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(command_qos, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t fixture_writer =
      dds_create_writer(participant, fixture_topic, command_qos, nullptr);
  const dds_entity_t trajectory_writer =
      dds_create_writer(participant, trajectory_topic, command_qos, nullptr);
  dds_delete_qos(command_qos);
  dds_qos_t* state_qos = dds_create_qos();
  dds_qset_reliability(state_qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(state_qos, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t proxy_reader = dds_create_reader(participant, proxy_topic, state_qos, nullptr);
  dds_delete_qos(state_qos);
  ASSERT_GT(fixture_writer, 0) << dds_strretcode(fixture_writer);
  ASSERT_GT(trajectory_writer, 0) << dds_strretcode(trajectory_writer);
  ASSERT_GT(proxy_reader, 0) << dds_strretcode(proxy_reader);

  Process launch(BinDir() + "/teleop", {"launch", config, "--insecure", "--duration", "8"},
                 tag + "_launch.log");
  // The newest proxy state, polled until `done` holds or `timeout_s` passes.
  teleop_msgs_msg_dds__ProxyState_ latest{};
  bool seen = false;
  auto wait = [&](auto done, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      void* sample = nullptr;
      dds_sample_info_t info;
      const dds_return_t n = dds_take(proxy_reader, &sample, &info, 1, 1);
      if (n > 0 && info.valid_data) {
        latest = *static_cast<const teleop_msgs_msg_dds__ProxyState_*>(sample);
        seen = true;
      }
      if (n > 0) dds_return_loan(proxy_reader, &sample, n);
      if (seen && done()) return true;
      SleepS(0.005);
    }
    return false;
  };
  ASSERT_TRUE(wait([] { return true; }, 8.0)) << "no proxy state\n" << launch.Log();
  EXPECT_EQ(latest.fixture, 3u) << "passive (dds::FixtureCode), the configuration's";
  EXPECT_EQ(latest.fixture_revision, 0u);
  EXPECT_EQ(latest.trajectory_revision, 0u);

  // teleop fixture active --speed-guidance on, from Cyclone.
  teleop_msgs_msg_dds__FixtureCommand_ fixture{};
  fixture.revision = MonotonicNs();
  fixture.stamp_ns = static_cast<std::int64_t>(fixture.revision);
  fixture.fixture = 2;  // dds::FixtureCode(kActive).
  fixture.speed_guidance = true;
  ASSERT_EQ(dds_write(fixture_writer, &fixture), DDS_RETCODE_OK);
  EXPECT_TRUE(wait([&] { return latest.fixture_revision == fixture.revision; }, 5.0))
      << "fixture_revision " << latest.fixture_revision << ", expected " << fixture.revision << "\n"
      << launch.Log();
  EXPECT_EQ(latest.fixture, 2u);
  EXPECT_TRUE(latest.speed_guidance);

  // Another circle (radius 0.12 m, constant 0.1 m/s), from Cyclone.
  teleop_msgs_msg_dds__Trajectory_ trajectory{};
  trajectory.revision = MonotonicNs();
  trajectory.stamp_ns = static_cast<std::int64_t>(trajectory.revision);
  char circle[] = "circle";
  char constant[] = "constant";
  trajectory.curve_type = circle;
  trajectory.normal[2] = 1.0;
  trajectory.reference[0] = 1.0;
  trajectory.radius = 0.12;
  trajectory.speed_type = constant;
  trajectory.speed = 0.1;
  trajectory.correction_gain = 200.0;  // core::GuidanceParams' defaults.
  trajectory.window_length = 0.05;
  ASSERT_EQ(dds_write(trajectory_writer, &trajectory), DDS_RETCODE_OK);
  EXPECT_TRUE(wait([&] { return latest.trajectory_revision == trajectory.revision; }, 5.0))
      << "trajectory_revision " << latest.trajectory_revision << ", expected "
      << trajectory.revision << "\n"
      << launch.Log();
  dds_delete(participant);
  ASSERT_TRUE(launch.Wait(15.0)) << launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << launch.DescribeExit() << "\n" << launch.Log();
}

/// Takes every valid sample of `reader` as T into `out`, with the time Cyclone got it.
template <typename T, typename F>
void TakeAll(dds_entity_t reader, F&& keep) {
  constexpr int kMax = 64;
  void* samples[kMax] = {nullptr};
  dds_sample_info_t infos[kMax];
  const dds_return_t n = dds_take(reader, samples, infos, kMax, kMax);
  for (dds_return_t i = 0; i < n; ++i) {
    if (infos[i].valid_data) keep(*static_cast<const T*>(samples[i]));
  }
  if (n > 0) dds_return_loan(reader, samples, n);
}

/// Takes and drops every sample `reader` holds.
void Drain(dds_entity_t reader) {
  constexpr int kMax = 64;
  for (;;) {
    void* samples[kMax] = {nullptr};
    dds_sample_info_t infos[kMax];
    const dds_return_t n = dds_take(reader, samples, infos, kMax, kMax);
    if (n <= 0) return;
    dds_return_loan(reader, samples, n);
  }
}

dds_entity_t Reader(dds_entity_t participant, const dds_topic_descriptor_t* descriptor,
                    const std::string& name, bool reliable) {
  const dds_entity_t topic =
      dds_create_topic(participant, descriptor, name.c_str(), nullptr, nullptr);
  if (topic < 0) return topic;
  dds_qos_t* qos = dds_create_qos();
  if (reliable) {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  } else {
    dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  }
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 256);
  const dds_entity_t reader = dds_create_reader(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  return reader;
}

double SteadyS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// It failed 3 of 3 on its first run (217 poses where 3 s at 50 Hz allow 182, 164 of them equal to
// a master state): the reliable readers' backlog from before the window was counted.
TEST(CycloneInterop, MirrorsToStandardTypesFollowTheMasterDecimated) {
  CleanSharedMemory();
  const int domain = 35 + static_cast<int>((getpid() + 7) % 180);
  const std::string ns = "mirror" + std::to_string(getpid());
  const std::string tag = "/tmp/teleop_it_" + std::to_string(getpid()) + "_cyclone_mirror";
  constexpr double kRateHz = 50.0;
  const std::string config = WriteTempFile(
      "cyclone_mirror.yaml", Yaml(domain, ns) +
                                 "ros2_mirror: {enabled: true, rate_hz: 50, frame_id: "
                                 "tool_base}\n");

  const dds_entity_t participant = CycloneParticipant(domain);
  ASSERT_GT(participant, 0) << dds_strretcode(participant);
  // RViz's default: reliable readers (the mirror writes with ROS 2's default QoS, reliable).
  const dds_entity_t pose = Reader(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                   "rt/" + ns + "/teleop/master/pose", true);
  const dds_entity_t twist = Reader(participant, &geometry_msgs_msg_dds__TwistStamped__desc,
                                    "rt/" + ns + "/teleop/master/twist", true);
  const dds_entity_t wrench = Reader(participant, &geometry_msgs_msg_dds__WrenchStamped__desc,
                                     "rt/" + ns + "/teleop/master/wrench", false);
  const dds_entity_t slave_pose = Reader(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                         "rt/" + ns + "/teleop/slave_1/pose", true);
  const dds_entity_t proxy_pose = Reader(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                         "rt/" + ns + "/teleop/proxy/pose", true);
  const dds_entity_t master = Reader(participant, &teleop_msgs_msg_dds__MasterState__desc,
                                     "rt/" + ns + "/teleop/master/state", false);
  for (const dds_entity_t r : {pose, twist, wrench, slave_pose, proxy_pose, master}) {
    ASSERT_GT(r, 0) << dds_strretcode(r);
  }

  Process launch(BinDir() + "/teleop", {"launch", config, "--insecure", "--duration", "9"},
                 tag + "_launch.log");
  SleepS(2.5);
  struct Timed {
    double at_s;  // When Cyclone took it (steady clock).
    double p[3];
    double v[3];
  };
  std::vector<Timed> states, poses;
  std::vector<std::int64_t> pose_stamps_ns;
  std::vector<std::string> frames;
  int twists = 0, wrenches = 0, slave_poses = 0, proxy_poses = 0;
  bool identity = true;
  // What the reliable readers (KEEP_LAST 256) queued since they matched is from before the
  // window: taken and dropped first, or it is counted as window samples older than any master
  // state the best-effort reader holds (217 poses for 182 allowed, 75 % matched, before this).
  for (const dds_entity_t r : {pose, twist, wrench, slave_pose, proxy_pose, master}) Drain(r);
  const double window_s = 3.0;
  const double end = SteadyS() + window_s;
  while (SteadyS() < end) {
    const double now = SteadyS();
    TakeAll<teleop_msgs_msg_dds__MasterState_>(master, [&](const auto& m) {
      states.push_back({now,
                        {m.position[0], m.position[1], m.position[2]},
                        {m.velocity[0], m.velocity[1], m.velocity[2]}});
    });
    TakeAll<geometry_msgs_msg_dds__PoseStamped_>(pose, [&](const auto& m) {
      poses.push_back({now, {m.pose.position.x, m.pose.position.y, m.pose.position.z}, {}});
      pose_stamps_ns.push_back(m.header.stamp.sec * 1'000'000'000LL + m.header.stamp.nanosec);
      frames.emplace_back(m.header.frame_id);
      identity = identity && m.pose.orientation.w == 1.0 && m.pose.orientation.x == 0.0 &&
                 m.pose.orientation.y == 0.0 && m.pose.orientation.z == 0.0;
    });
    TakeAll<geometry_msgs_msg_dds__TwistStamped_>(twist, [&](const auto&) { ++twists; });
    TakeAll<geometry_msgs_msg_dds__WrenchStamped_>(wrench, [&](const auto&) { ++wrenches; });
    TakeAll<geometry_msgs_msg_dds__PoseStamped_>(slave_pose, [&](const auto&) { ++slave_poses; });
    TakeAll<geometry_msgs_msg_dds__PoseStamped_>(proxy_pose, [&](const auto&) { ++proxy_poses; });
    SleepS(0.002);
  }
  dds_delete(participant);

  // Decimated: about rate_hz * window (a loaded machine may lose ticks, never add them).
  const double expected = kRateHz * window_s;
  std::cout << "[ CYCLONE ] mirror: " << poses.size() << " poses, " << twists << " twists, "
            << wrenches << " wrenches, " << proxy_poses << " proxy and " << slave_poses
            << " slave_1 poses in " << window_s << " s at rate_hz " << kRateHz << "; "
            << states.size() << " master states\n";
  ASSERT_GT(static_cast<double>(poses.size()), 0.4 * expected) << launch.Log();
  EXPECT_LT(static_cast<double>(poses.size()), 1.2 * expected + 2);
  EXPECT_GT(twists, 0.4 * expected);
  EXPECT_GT(wrenches, 0.4 * expected);
  EXPECT_GT(proxy_poses, 0.4 * expected);
  EXPECT_GT(slave_poses, 0.4 * expected);
  ASSERT_GT(states.size(), static_cast<std::size_t>(window_s * 1000.0 / 3.0));
  EXPECT_TRUE(identity) << "orientation: the identity quaternion (position-only tool)";
  for (const std::string& f : frames) ASSERT_EQ(f, "tool_base");
  for (std::size_t i = 1; i < pose_stamps_ns.size(); ++i) {
    ASSERT_GT(pose_stamps_ns[i], pose_stamps_ns[i - 1]) << "pose " << i;
  }
  // Each mirrored pose is a master state Cyclone also received (the same doubles), and one of
  // the newest: received at most a decimation period (+ 0.25 s for a loaded machine) earlier.
  int matched = 0;
  double worst_lag_s = 0.0;
  for (const Timed& p : poses) {
    for (auto it = states.rbegin(); it != states.rend(); ++it) {
      if (it->p[0] == p.p[0] && it->p[1] == p.p[1] && it->p[2] == p.p[2]) {
        ++matched;
        worst_lag_s = std::max(worst_lag_s, p.at_s - it->at_s);
        break;
      }
    }
  }
  std::cout << "[ CYCLONE ] mirror: " << matched << " of " << poses.size()
            << " poses equal a master state, worst lag " << worst_lag_s << " s\n";
  // Not all: the first poses may mirror states from before Cyclone's master reader matched, and
  // that best-effort reader may lose one.
  EXPECT_GE(matched, static_cast<int>(0.9 * static_cast<double>(poses.size())));
  EXPECT_LT(worst_lag_s, 1.0 / kRateHz + 0.25);
  EXPECT_NE(launch.Log().find("ros2-mirror"), std::string::npos) << launch.Log();
}

// With DDS Security (the launch's default) the mirror reads with the keystore and writes the
// mirrors from a plain participant: Cyclone, which has no keystore, gets the mirrors and none of
// the protected streams.
TEST(CycloneInterop, ASecureLaunchMirrorsInTheClearAndKeepsItsStreamsFromCyclone) {
  CleanSharedMemory();
  StateHome state("cyclone_secure");
  const int domain = 35 + static_cast<int>((getpid() + 11) % 180);
  const std::string ns = "smirror" + std::to_string(getpid());
  const std::string tag = "/tmp/teleop_it_" + std::to_string(getpid()) + "_cyclone_secure";
  constexpr double kRateHz = 50.0;
  const std::string config =
      WriteTempFile("cyclone_secure_mirror.yaml",
                    Yaml(domain, ns) + "ros2_mirror: {enabled: true, rate_hz: 50}\n");
  const dds_entity_t participant = CycloneParticipant(domain);
  ASSERT_GT(participant, 0) << dds_strretcode(participant);
  const dds_entity_t pose = Reader(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                   "rt/" + ns + "/teleop/master/pose", true);
  const dds_entity_t master = Reader(participant, &teleop_msgs_msg_dds__MasterState__desc,
                                     "rt/" + ns + "/teleop/master/state", false);
  ASSERT_GT(pose, 0) << dds_strretcode(pose);
  ASSERT_GT(master, 0) << dds_strretcode(master);
  Process launch(BinDir() + "/teleop", {"launch", config, "--duration", "9"}, tag + "_launch.log");
  SleepS(2.5);
  Drain(pose);
  int poses = 0, states = 0;
  const double window_s = 3.0;
  const double end = SteadyS() + window_s;
  while (SteadyS() < end) {
    TakeAll<geometry_msgs_msg_dds__PoseStamped_>(pose, [&](const auto&) { ++poses; });
    TakeAll<teleop_msgs_msg_dds__MasterState_>(master, [&](const auto&) { ++states; });
    SleepS(0.002);
  }
  dds_delete(participant);
  ASSERT_TRUE(launch.Wait(15.0)) << launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << launch.DescribeExit() << "\n" << launch.Log();
  std::cout << "[ CYCLONE ] secure launch: " << poses << " mirrored poses, " << states
            << " master states in " << window_s << " s\n";
  EXPECT_GT(static_cast<double>(poses), 0.4 * kRateHz * window_s) << launch.Log();
  EXPECT_EQ(states, 0) << "a participant without the keystore read master/state";
  EXPECT_NE(launch.Log().find("security on"), std::string::npos) << launch.Log();
  EXPECT_NE(launch.Log().find("writes the mirrors in the clear"), std::string::npos)
      << launch.Log();
}

}  // namespace
}  // namespace teleop::testing

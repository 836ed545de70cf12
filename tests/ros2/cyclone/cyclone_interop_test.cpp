// Cross-vendor interoperability (docs/ros2.md): a reader of Eclipse Cyclone DDS, typed from
// ros2/teleop_msgs the way rosidl would (teleop_msgs::msg::dds_::MasterState_, @final), receives
// the master's 1 kHz stream of a `teleop launch` and decodes plausible values. Run inside a
// private network namespace (tools/test.sh).
#include "MasterState_.h"
#include "process.hpp"

#include <dds/dds.h>
#include <gtest/gtest.h>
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

void SleepS(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

std::string Yaml(int domain, const std::string& ns) {
  return "fixture: {kind: passive, speed_guidance: true}\n"
         "engine: {coupling: {stiffness: 100.0}}\n"
         "master_plant: {mass: 0.06, damping: 0.5}\n"
         "trajectory:\n"
         "  curve: {type: circle, centre: [0, 0, 0], normal: [0, 0, 1], radius: 0.1, "
         "reference: [1, 0, 0]}\n"
         "  speed: {type: cosine, mean: 0.21, amplitude: 0.2}\n"
         "initial_position: [0.1, 0, 0]\n"
         "operator: {type: tracking, hand_stiffness: 50.0, hand_damping: 2.0, lead_time: 0.05}\n"
         "dds: {domain: " +
         std::to_string(domain) + ", namespace: " + ns + "}\n";
}

struct Received {
  std::uint64_t seq;
  std::int64_t stamp_ns;
  std::uint32_t source_id;
  double position[3];
  double velocity[3];
  std::uint32_t commands_accepted;
};

TEST(CycloneInterop, ReaderOfAnotherVendorDecodesTheMasterStream) {
  CleanSharedMemory();
  const int domain = 35 + static_cast<int>(getpid() % 180);
  const std::string ns = "cyclone" + std::to_string(getpid());
  const std::string tag = "/tmp/teleop_it_" + std::to_string(getpid()) + "_cyclone";
  const std::string config = WriteTempFile("cyclone.yaml", Yaml(domain, ns));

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
  const dds_entity_t participant = dds_create_participant(domain, nullptr, nullptr);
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
  // The proxy closes the loop: the master accepts its force commands as the samples go by.
  EXPECT_GT(increasing, got.size() / 4) << "commands_accepted rising between samples";
  // The Cyclone reader does not disturb the launch.
  ASSERT_TRUE(launch.Wait(15.0)) << launch.Log();
  EXPECT_EQ(launch.ExitCode(), 0) << launch.DescribeExit() << "\n" << launch.Log();
}

}  // namespace
}  // namespace teleop::testing

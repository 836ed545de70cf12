#pragma once
// `teleop record --mcap FILE` and `teleop replay FILE` (mcap_commands.cpp; docs/recording.md,
// "MCAP recordings").

#include "dds_options.hpp"

#include <string>
#include <vector>

namespace teleop::tools {

struct McapRecordOptions {
  std::string path;
  std::vector<std::string> topics;  ///< TopicKey or suffix; empty: every topic.
  std::string compression = "zstd";
  double duration = 0.0;  ///< s; 0: until Ctrl-C / SIGTERM.
  double chunk_s = 1.0;   ///< A chunk is written at least this often, s.
  std::string seen_log;   ///< Optional CSV of every sample taken from the queues (tests).
  /// SCHED_FIFO priority (1..99) of the recorder's DDS threads, which take the samples; its
  /// writer thread (compression, file) stays SCHED_OTHER. 0: off. A busy machine then cannot
  /// starve the takers (docs/recording.md, "Keeping up").
  int dds_priority = 0;
};

/// Records the chosen topics into an MCAP file; returns the exit code.
int RecordMcap(const McapRecordOptions& options, const DdsOptions& dds);

/// "MasterState", ... : the IDL struct of a topic (schema teleop_msgs/msg/<name>).
const char* TopicTypeName(dds::TopicId id);
/// The ROS topic name rosbag2 would store: "/" + namespace + "/teleop/" + suffix.
std::string RosTopicName(const std::string& name_space, dds::TopicId id);
/// The TopicId of a recorded channel's topic (a ROS name or a DDS name, any namespace): the part
/// from "teleop/" on. False when it is not one of ours.
bool TopicOfChannel(const std::string& topic, dds::TopicId& id);

/// `teleop replay FILE [--rate X] [--loop]`.
void RegisterReplayCommand(CLI::App& app, int& exit_code);

}  // namespace teleop::tools

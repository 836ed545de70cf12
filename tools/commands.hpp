#pragma once
// Subcommands of build/bin/teleop, registered by the part of the project that owns them.

#include <CLI/CLI.hpp>

namespace teleop::tools {

/// `teleop sim ...`: in-process lockstep simulations (sim_commands.cpp).
void RegisterSimCommands(CLI::App& app, int& exit_code);
/// `teleop sim experiment ...`: the paper's section VI experiments (experiment_commands.cpp),
/// added under the `sim` subcommand.
void RegisterExperimentCommands(CLI::App& sim, int& exit_code);
/// `teleop record FILE`: a demonstration recorded from DDS (record_command.cpp).
void RegisterRecordCommand(CLI::App& app, int& exit_code);
/// `teleop bench ...`: benchmarks of the core and of the distributed loop (bench_command.cpp).
void RegisterBenchCommands(CLI::App& app, int& exit_code);
/// `teleop launch|fixture|trajectory|echo|status ...`: the distributed system (dds_commands.cpp).
void RegisterDdsCommands(CLI::App& app, int& exit_code);
/// `teleop link set|status`: the link emulator (link_command.cpp, docs/link.md).
void RegisterLinkCommands(CLI::App& app, int& exit_code);
/// `teleop keys create|check DIR`: the DDS Security keystore (keys_command.cpp).
void RegisterKeysCommand(CLI::App& app, int& exit_code);
/// `teleop view`: the live browser view and Foxglove WebSocket server (view_command.cpp).
void RegisterViewCommand(CLI::App& app, int& exit_code);
/// `teleop doctor`: what a deployment needs, OK/WARN/FAIL with fixes (doctor_command.cpp).
void RegisterDoctorCommand(CLI::App& app, int& exit_code);
/// `teleop ros2-mirror`: our states as standard ROS 2 types (mirror_command.cpp, docs/ros2.md).
void RegisterMirrorCommand(CLI::App& app, int& exit_code);

}  // namespace teleop::tools

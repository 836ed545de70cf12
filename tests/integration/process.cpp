#include "process.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace teleop::testing {

std::string Process::Log() const {
  std::ifstream in(log_path_);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string BinDir() {
  const char* dir = std::getenv("TELEOP_BIN_DIR");
  return dir ? dir : TELEOP_TEST_BIN_DIR;
}
std::string SourceDir() {
  const char* dir = std::getenv("TELEOP_SOURCE_DIR");
  return dir ? dir : TELEOP_TEST_SOURCE_DIR;
}

std::string WriteTempFile(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/teleop_it_" + std::to_string(getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

void CleanSharedMemory() {
  if (std::system("fastdds shm clean >/dev/null 2>&1") != 0) {
    // Best effort: the tool may be missing; leftovers do not break later runs.
  }
}

void SleepS(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

StateHome::StateHome(const std::string& tag)
    : dir_("/tmp/teleop_it_" + std::to_string(getpid()) + "_" + tag + "_state") {
  std::filesystem::remove_all(dir_);
  std::filesystem::create_directories(dir_);
  setenv("XDG_STATE_HOME", dir_.c_str(), 1);
}

StateHome::~StateHome() {
  unsetenv("XDG_STATE_HOME");
  std::error_code ignored;
  std::filesystem::remove_all(dir_, ignored);
}

std::string CircleSceneYaml(int domain, const std::string& ns, const std::string& fixture,
                            const std::string& dds_extra) {
  return "fixture: " + fixture +
         "\n"
         "engine: {coupling: {stiffness: 100.0}}\n"
         "master_plant: {mass: 0.06, damping: 0.5}\n"
         "trajectory:\n"
         "  curve: {type: circle, centre: [0, 0, 0], normal: [0, 0, 1], radius: 0.1, "
         "reference: [1, 0, 0]}\n"
         "  speed: {type: cosine, mean: 0.21, amplitude: 0.2}\n"
         "initial_position: [0.1, 0, 0]\n"
         "operator: {type: tracking, hand_stiffness: 50.0, hand_damping: 2.0, lead_time: 0.05}\n"
         "dds: {domain: " +
         std::to_string(domain) + ", namespace: " + ns +
         (dds_extra.empty() ? "" : ", " + dds_extra) + "}\n";
}

}  // namespace teleop::testing

#include "process.hpp"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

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

}  // namespace teleop::testing

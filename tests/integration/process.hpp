#pragma once
// A child process for the integration tests (rt::ChildProcess): output to a log file, killed
// (SIGKILL) by the destructor if still running.

#include <teleop/rt/process.hpp>

#include <string>
#include <vector>

namespace teleop::testing {

class Process : public rt::ChildProcess {
 public:
  Process(const std::string& program, const std::vector<std::string>& args,
          const std::string& log_path)
      : rt::ChildProcess(program, args, log_path), log_path_(log_path) {}

  bool running() { return Running(); }
  std::string Log() const;

 private:
  std::string log_path_;
};

std::string BinDir();
std::string SourceDir();
/// Writes `text` to a fresh file under /tmp and returns its path.
std::string WriteTempFile(const std::string& name, const std::string& text);
/// Removes shared-memory files of dead Fast DDS processes (`fastdds shm clean`).
void CleanSharedMemory();

}  // namespace teleop::testing

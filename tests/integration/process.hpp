#pragma once
// A child process for the integration tests: started with posix_spawn, output to a log file,
// killed (SIGKILL) by the destructor if still running.

#include <sys/types.h>

#include <string>
#include <vector>

namespace teleop::testing {

class Process {
 public:
  Process(const std::string& program, const std::vector<std::string>& args, const std::string& log_path);
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  void Signal(int sig);
  /// Waits at most `timeout_s`; true when it exited (status in status()).
  bool Wait(double timeout_s);
  bool running();
  int status() const { return status_; }
  /// Exit code, or -signal when killed.
  int ExitCode() const;
  std::string Log() const;
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
  std::string log_path_;
};

std::string BinDir();
std::string SourceDir();
/// Writes `text` to a fresh file under /tmp and returns its path.
std::string WriteTempFile(const std::string& name, const std::string& text);
/// Removes shared-memory files of dead Fast DDS processes (`fastdds shm clean`).
void CleanSharedMemory();

}  // namespace teleop::testing

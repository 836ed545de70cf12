#pragma once
// A child process started with posix_spawn (the launcher's nodes, the benchmark's runs, the
// integration tests' processes): output to a log file or inherited, extra environment entries,
// reaped without blocking, SIGKILLed and reaped by the destructor if still running. Setup-time
// code: it allocates and may throw std::runtime_error, never in a loop.

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace teleop::rt {

class ChildProcess {
 public:
  /// Starts `program` with `args`. `log_path` empty: stdout and stderr are this process's;
  /// otherwise both go to that file (truncated). `extra_env`: "KEY=VALUE" entries added to, or
  /// replacing, this process's environment. Throws std::runtime_error naming the program.
  ChildProcess(const std::string& program, const std::vector<std::string>& args,
               const std::string& log_path = "", const std::vector<std::string>& extra_env = {});
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  /// The program's file name ("master_node").
  const std::string& name() const { return name_; }
  /// Reaps the child if it ended (never blocks); true while it runs.
  bool Running();
  /// Waits at most `timeout_s`; true once it ended (its status in status()).
  bool Wait(double timeout_s);
  /// Sends `sig` if it still runs.
  void Signal(int sig);
  /// Sends `sig`, then SIGKILL if it has not ended after `grace_s`; reaps it.
  void Stop(int sig, double grace_s);
  /// The wait status (waitpid) once it ended.
  int status() const { return status_; }
  /// Exit code, or -signal when killed (-1000 while running).
  int ExitCode() const;
  /// "exit code 0", "killed by signal Killed", ...
  std::string DescribeExit() const;

 private:
  std::string name_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

/// "exit code N" / "killed by signal NAME" for a waitpid status.
std::string DescribeExitStatus(int status);

/// The directory of this process's executable (/proc/self/exe), "." when unknown.
std::filesystem::path ExecutableDir();

/// Moves the calling thread (and the threads it creates later) into the network namespace
/// /run/netns/`name`; sockets opened before keep theirs. Throws std::runtime_error naming the
/// path and the reason (e.g. not root).
void EnterNetworkNamespace(const std::string& name);

}  // namespace teleop::rt

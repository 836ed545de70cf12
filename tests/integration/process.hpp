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
/// Sleeps `s` seconds.
void SleepS(double s);

/// $XDG_STATE_HOME of this test process and of every process it starts (they inherit it): where
/// `teleop launch` keeps its keystores; a fresh folder under /tmp, removed at the end.
class StateHome {
 public:
  explicit StateHome(const std::string& tag);
  ~StateHome();
  StateHome(const StateHome&) = delete;
  StateHome& operator=(const StateHome&) = delete;

 private:
  std::string dir_;
};
/// The circle scene several multi-process tests run on `domain` and namespace `ns`: a 0.1 m
/// circle at a cosine speed of 0.01-0.41 m/s from (0.1, 0, 0), the tracking hand, K = 100 N/m,
/// M = 0.06 kg; `fixture` the flow map of the fixture section, `dds_extra` more keys of the dds
/// section ("udp_only: true"). No `slaves:` section.
std::string CircleSceneYaml(int domain, const std::string& ns,
                            const std::string& fixture = "{kind: passive, speed_guidance: true}",
                            const std::string& dds_extra = "");

}  // namespace teleop::testing

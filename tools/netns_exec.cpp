// teleop_netns_exec NETNS PARENT_PID SIGNAL PROGRAM [ARGS...]: how `teleop launch` starts every
// child (tools/hosts.hpp). It asks the kernel to send SIGNAL when its parent dies
// (PR_SET_PDEATHSIG, kept across exec), so a SIGKILLed launcher leaves no node running; it
// enters the network namespace /run/netns/NETNS ("-": stays where it is); then it becomes
// PROGRAM (execv: the pid, the launcher's child, is kept).
#include <fcntl.h>
#include <sched.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr,
                 "usage: teleop_netns_exec NETNS|- PARENT_PID SIGNAL PROGRAM [ARGS...] "
                 "(started by teleop launch)\n");
    return 2;
  }
  const std::string netns = argv[1];
  const long parent = std::strtol(argv[2], nullptr, 10);
  const int signal = static_cast<int>(std::strtol(argv[3], nullptr, 10));
  if (prctl(PR_SET_PDEATHSIG, signal) != 0) {
    std::fprintf(stderr, "teleop_netns_exec: prctl(PR_SET_PDEATHSIG): %s\n", std::strerror(errno));
    return 2;
  }
  if (getppid() != parent) return 3;  // The launcher died before the request took effect.
  if (netns != "-") {
    const std::string path = "/run/netns/" + netns;
    const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || setns(fd, CLONE_NEWNET) != 0) {
      std::fprintf(stderr, "teleop_netns_exec: cannot enter network namespace %s: %s\n",
                   path.c_str(), std::strerror(errno));
      return 2;
    }
    close(fd);
  }
  std::vector<char*> args(argv + 4, argv + argc);
  args.push_back(nullptr);
  execv(argv[4], args.data());
  std::fprintf(stderr, "teleop_netns_exec: cannot run %s: %s\n", argv[4], std::strerror(errno));
  return 127;
}

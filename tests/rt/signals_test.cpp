// The stop request (rt/signals.hpp): SIGINT and SIGTERM set it instead of ending the process.
// Each case runs in a forked child, whose stop flag starts clear.
#include <teleop/rt/signals.hpp>

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

namespace teleop::rt {
namespace {

/// The child's wait status after: install the handlers (or not), raise `sig`, exit 0 if a stop
/// was requested, 1 if not.
int RaiseInChild(int sig, bool install) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (install) InstallStopHandlers();
    const bool before = StopRequested();
    raise(sig);
    _exit(!before && StopRequested() ? 0 : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

TEST(StopHandlers, SigtermAndSigintRequestAStopAndTheProcessLivesOn) {
  for (int sig : {SIGTERM, SIGINT}) {
    const int status = RaiseInChild(sig, true);
    ASSERT_TRUE(WIFEXITED(status)) << "signal " << sig << " ended the process";
    EXPECT_EQ(WEXITSTATUS(status), 0) << "signal " << sig;
  }
}

TEST(StopHandlers, WithoutTheHandlersTheSignalEndsTheProcess) {
  const int status = RaiseInChild(SIGTERM, false);  // The check above can fail.
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
}

TEST(StopHandlers, RequestStopSetsTheSameFlag) {
  const pid_t pid = fork();
  if (pid == 0) {
    const bool before = StopRequested();
    RequestStop();
    _exit(!before && StopRequested() ? 0 : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

}  // namespace
}  // namespace teleop::rt

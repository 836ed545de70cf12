// Child processes (rt/process.hpp): exit codes, signals, the log file, the extra environment.
#include <teleop/rt/process.hpp>

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace teleop::rt {
namespace {

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string LogPath(const std::string& tag) {
  return "/tmp/teleop_rt_test_" + std::to_string(getpid()) + "_" + tag + ".log";
}

TEST(ChildProcess, ReportsTheExitCodeAndWritesStdoutAndStderrToTheLog) {
  const std::string log = LogPath("exit");
  ChildProcess child("/bin/sh", {"-c", "echo out; echo err 1>&2; exit 3"}, log);
  ASSERT_TRUE(child.Wait(10.0));
  EXPECT_FALSE(child.Running());
  EXPECT_EQ(child.ExitCode(), 3);
  EXPECT_EQ(child.DescribeExit(), "exit code 3");
  EXPECT_EQ(child.name(), "sh");
  EXPECT_EQ(Read(log), "out\nerr\n");
}

TEST(ChildProcess, StopSendsTheSignalThenKillsWhatIgnoresIt) {
  ChildProcess polite("/bin/sleep", {"30"}, LogPath("polite"));
  EXPECT_TRUE(polite.Running());
  polite.Stop(SIGTERM, 5.0);
  EXPECT_EQ(polite.ExitCode(), -SIGTERM);

  ChildProcess stubborn("/bin/sh", {"-c", "trap '' TERM; exec sleep 30"}, LogPath("stubborn"));
  ASSERT_TRUE(stubborn.Running());
  // Give the shell time to install its trap; a TERM before it would end it politely.
  ::usleep(200'000);
  stubborn.Stop(SIGTERM, 0.3);
  EXPECT_EQ(stubborn.ExitCode(), -SIGKILL);
}

TEST(ChildProcess, ExtraEnvironmentAddsAndOverrides) {
  const std::string log = LogPath("env");
  setenv("TELEOP_RT_TEST_A", "parent", 1);
  ChildProcess child("/bin/sh", {"-c", "echo $TELEOP_RT_TEST_A $TELEOP_RT_TEST_B"}, log,
                     {"TELEOP_RT_TEST_A=child", "TELEOP_RT_TEST_B=added"});
  ASSERT_TRUE(child.Wait(10.0));
  EXPECT_EQ(Read(log), "child added\n");
}

TEST(ChildProcess, AMissingProgramIsAnErrorNamingIt) {
  try {
    ChildProcess child("/nonexistent/teleop_program", {}, LogPath("missing"));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/teleop_program"), std::string::npos);
  }
}

TEST(ChildProcess, TheDestructorKillsAndReapsARunningChild) {
  pid_t pid = -1;
  {
    ChildProcess child("/bin/sleep", {"30"}, LogPath("destructor"));
    pid = child.pid();
    ASSERT_EQ(kill(pid, 0), 0);
  }
  EXPECT_NE(kill(pid, 0), 0);  // Gone and reaped (a zombie would still accept signal 0).
}

}  // namespace
}  // namespace teleop::rt

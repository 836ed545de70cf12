// The progress line of long `teleop` commands (tools/progress.hpp), and the reporter itself with
// stderr sent to a file (not a terminal: plain lines, the last one with "done").
#include "../../tools/progress.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace teleop::tools {
namespace {

TEST(ProgressLine, CountsPercentAndTheTimeLeftAtTheRateSoFar) {
  EXPECT_EQ(ProgressLine("population", 25, 100, 10.0),
            "population: 25/100 (25 %), 10 s, ~30 s left");
  EXPECT_EQ(ProgressLine("population", 0, 100, 3.0), "population: 0/100 (0 %), 3 s");
  EXPECT_EQ(ProgressLine("bench", 0, 0, 42.4), "bench: 42 s");
}

TEST(Progress, WithoutATerminalWritesPlainLinesAndAFinalDoneLine) {
  const std::string path = "/tmp/teleop_progress_" + std::to_string(getpid()) + ".txt";
  std::fflush(stderr);
  const int saved = dup(STDERR_FILENO);
  ASSERT_NE(std::freopen(path.c_str(), "w", stderr), nullptr);
  {
    Progress progress("runs", 4, /*tty=*/0);
    for (int i = 0; i < 4; ++i) progress.Advance();
  }
  std::fflush(stderr);
  dup2(saved, STDERR_FILENO);
  close(saved);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str().find('\r'), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("runs: 4/4 (100 %)"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find(" done\n"), std::string::npos) << text.str();
  std::remove(path.c_str());
}

}  // namespace
}  // namespace teleop::tools

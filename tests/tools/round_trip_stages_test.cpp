// The launch report's round trip by stage (tools/round_trip_stages.hpp) from hand-made stamps:
// the stages and their nearest-rank percentiles, a sample on another clock left out and counted,
// a master state that repeats its command counted once.
#include "../../tools/round_trip_stages.hpp"

#include <gtest/gtest.h>

#include <string>

namespace teleop::tools {
namespace {

using teleop_msgs::msg::ForceCommand;
using teleop_msgs::msg::MasterState;

ForceCommand Command(std::uint64_t seq, std::int64_t master_stamp, std::int64_t out_ns,
                     std::int64_t step_ns) {
  ForceCommand c;
  c.seq(seq);
  c.master_stamp_ns(master_stamp);
  c.master_receive_ns(master_stamp + out_ns);
  c.stamp_ns(master_stamp + out_ns + step_ns);
  return c;
}

MasterState Master(std::uint64_t last_command_seq, std::int64_t round_trip_ns) {
  MasterState m;
  m.last_command_seq(last_command_seq);
  m.round_trip_ns(round_trip_ns);
  return m;
}

TEST(RoundTripStages, EachStageFromTheStampsWithNearestRankPercentiles) {
  RoundTripStages stages;
  EXPECT_EQ(stages.Report(), "");  // Nothing yet: no line.
  // 100 commands: out 101..200 us, proxy step 10 us, back 60 us; round trip 171..270 us.
  for (std::uint64_t i = 1; i <= 100; ++i) {
    const std::int64_t stamp = static_cast<std::int64_t>(i) * 1'000'000;
    const std::int64_t out = (100 + static_cast<std::int64_t>(i)) * 1000;
    stages.OnCommand(Command(i, stamp, out, 10'000));
    stages.OnMaster(Master(i, out + 10'000 + 60'000));
    stages.OnMaster(Master(i, out + 10'000 + 60'000));  // The same command again: once.
  }
  const std::string report = stages.Report();
  EXPECT_NE(report.find("100 samples"), std::string::npos) << report;
  // Nearest rank: p50 = v[50], p99 = v[99] of the sorted 100.
  EXPECT_NE(report.find("total 221 / 270 / 270"), std::string::npos) << report;
  EXPECT_NE(report.find("master -> proxy wake 151 / 200 / 200"), std::string::npos) << report;
  EXPECT_NE(report.find("proxy step 10 / 10 / 10"), std::string::npos) << report;
  EXPECT_NE(report.find("proxy -> master callback 60 / 60 / 60"), std::string::npos) << report;
  EXPECT_EQ(report.find("left out"), std::string::npos) << report;
}

TEST(RoundTripStages, StampsOnAnotherClockAreLeftOutAndCounted) {
  RoundTripStages stages;
  // The proxy's clock 5 s behind the master's: its wake comes "before" the master's write.
  stages.OnCommand(Command(1, 10'000'000'000, -5'000'000'000, 10'000));
  stages.OnMaster(Master(1, 200'000));
  EXPECT_EQ(stages.Report(), "");  // No sample kept.
  stages.OnCommand(Command(2, 11'000'000'000, 100'000, 10'000));
  stages.OnMaster(Master(2, 170'000));
  const std::string report = stages.Report();
  EXPECT_NE(report.find("1 samples"), std::string::npos) << report;
  EXPECT_NE(report.find("1 left out (stamps on different clocks)"), std::string::npos) << report;
  // A master state about a command never seen (or overwritten in the ring) adds nothing.
  stages.OnMaster(Master(7, 170'000));
  EXPECT_EQ(stages.Report(), report);
}

}  // namespace
}  // namespace teleop::tools

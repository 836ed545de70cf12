// The payloads of issue 11 that aborted a node (header `00 07 00 00`, 0xFF fill, booleans that
// are neither 0 nor 1, truncation), for every wire type, in process: each is refused by
// GuardedType and counted once, and the valid seeds they were made from are accepted. The same
// payloads go over real DDS to real nodes in tests/integration/malformed_test.cpp.
#include "wire_harness.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/convert.hpp>

#include <gtest/gtest.h>

#include <limits>

namespace teleop::fuzz {
namespace {

TEST(WireCorpus, SeedsAreAcceptedAndKnownBadPayloadsAreRefusedAndCounted) {
  const auto targets = MakeTargets();
  ASSERT_EQ(targets.size(), 7u);
  for (const auto& target : targets) {
    for (const Bytes& seed : target->Seeds()) {
      const Result r = target->Feed(seed);
      EXPECT_EQ(r.outcome, Outcome::kAccepted) << target->name() << ": " << r.problem << "\n"
                                               << Hex(seed);
    }
    const std::vector<Bytes> bad = KnownBadPayloads(*target);
    EXPECT_GE(bad.size(), 5u);
    // A type with booleans cannot decode a 0xFF body; one without decodes it as NaNs and huge
    // integers, which the node rejects (counted there).
    const bool has_booleans = !target->BoolOffsets().empty();
    for (const Bytes& b : bad) {
      const Result r = target->Feed(b);  // Feed checks the count rose by exactly one.
      if (has_booleans) {
        EXPECT_EQ(r.outcome, Outcome::kMalformed) << target->name() << ": " << r.problem << "\n"
                                                  << Hex(b);
      } else {
        EXPECT_TRUE(r.outcome == Outcome::kMalformed || r.outcome == Outcome::kRejected)
            << target->name() << ": " << r.problem << "\n"
            << Hex(b);
      }
    }
  }
}

TEST(WireCorpus, EveryBooleanOfTheWireTypesIsFound) {
  // The boolean corpus is only as good as the offsets: one per boolean field of the IDL.
  for (const auto& target : MakeTargets()) {
    const std::string name = target->name();
    const std::size_t expected = name == "MasterState"                              ? 3
                                 : name == "ProxyState"                             ? 2
                                 : name == "FixtureCommand" || name == "Trajectory" ? 1
                                                                                    : 0;
    EXPECT_EQ(target->BoolOffsets().size(), expected) << name;
  }
}

TEST(WireCorpus, TheMutatorIsDeterministicAndChangesThePayload) {
  const Bytes seed = MakeTargets().front()->Seeds().front();
  Mutator a(7), b(7);
  int changed = 0;
  for (int i = 0; i < 100; ++i) {
    const Bytes x = a.Mutate(seed);
    EXPECT_EQ(x, b.Mutate(seed));
    changed += x != seed;
  }
  EXPECT_GE(changed, 90);
}

// Found by the fuzzer: a circle centred at 1e236 m was accepted and its field overflowed.
TEST(WireCorpus, ATrajectoryWithANumberBeyondTheBoundIsRejectedNamingTheField) {
  config::TrajectoryConfig t;
  teleop_msgs::msg::Trajectory m = dds::ToMessage(t, 1);
  m.centre()[1] = 1e236;
  EXPECT_EQ(dds::FromMessage(m, t),
            "trajectory.centre: expected finite numbers within +-1e+06, "
            "found 1e+236");
  m = dds::ToMessage(t, 1);
  m.points() = {0.0, 0.0, 0.0, 1.0, std::numeric_limits<double>::infinity(), 0.0};
  EXPECT_NE(dds::FromMessage(m, t).find("trajectory.points: expected finite"), std::string::npos);
  m.points() = {0.0, 0.0, 0.0, 1.0, 0.0, 0.0};
  EXPECT_EQ(dds::FromMessage(m, t), "");
}

}  // namespace
}  // namespace teleop::fuzz

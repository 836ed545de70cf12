#pragma once
// Forwarding header: the clock moved to the real-time library (teleop/rt/clock.hpp). Kept until
// every part includes the new path; then removed.
#include <teleop/rt/clock.hpp>

#include <cstdint>

namespace teleop::dds {
using rt::kMaxCatchUpPeriods;
using rt::MonotonicNs;
using rt::SleepUntilNs;
using rt::WaitForNextPeriod;

/// A random, non-zero id for this process: messages carry it so a restarted node is a new source.
std::uint32_t NewSourceId();
}  // namespace teleop::dds

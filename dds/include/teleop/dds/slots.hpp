#pragma once
// Forwarding header: the slots moved to the real-time library (teleop/rt/slots.hpp). Kept until
// every part includes the new path; then removed.
#include <teleop/rt/slots.hpp>

namespace teleop::dds {
using rt::LatestSlot;
using rt::Mailbox;
using rt::SpscRing;
}  // namespace teleop::dds

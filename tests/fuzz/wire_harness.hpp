#pragma once
// What a node does with bytes from the wire, for every wire type, without DDS: deserialisation
// through dds::GuardedType (what every Participant reader uses), the node's conversion to core
// types (dds/convert.cpp and each node's edge), and the validation the receiving node runs
// (MasterSafety, ProxySupervisor, SlaveSupervisor, FixtureFromCode, BuildGuidanceField). Used by
// the seeded random-payload fuzzer (wire_fuzz.cpp) and by the corpus regression test.
//
// The invariant checked for every payload: either it is rejected and counted (GuardedType drops it
// and dds::MalformedSamples() rises by exactly one, or the node's validation rejects it under its
// counter), or it is accepted and valid: every field the node uses is finite and in range, and
// whatever the node computes from it (force to the device, force to the master, slave target) is
// finite and bounded.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace teleop::fuzz {

using Bytes = std::vector<unsigned char>;

/// How one payload ended.
enum class Outcome {
  kMalformed,  ///< GuardedType refused it and counted it.
  kRejected,   ///< Decoded, then rejected by the node's validation (counted there).
  kAccepted,   ///< Decoded, accepted, and everything checked was finite and in range.
  kViolation,  ///< Neither: a defect (the message says what).
};

struct Result {
  Outcome outcome = Outcome::kViolation;
  std::string problem;  ///< For kViolation: what was wrong.
};

/// One wire type: its valid seed payloads and the node's path for a payload.
class WireTarget {
 public:
  virtual ~WireTarget() = default;
  virtual const char* name() const = 0;
  /// Valid serialised samples (plain CDR little endian), each accepted by Feed.
  virtual std::vector<Bytes> Seeds() const = 0;
  /// Offsets of boolean bytes in Seeds()[0] (found by serialising false and true).
  virtual std::vector<std::size_t> BoolOffsets() const = 0;
  /// Deserialise (GuardedType), convert, validate, check.
  virtual Result Feed(const Bytes& payload) = 0;
};

/// The seven wire types: ForceCommand, MasterState, ProxyState, SlaveState, SlaveCommand,
/// FixtureCommand, Trajectory.
std::vector<std::unique_ptr<WireTarget>> MakeTargets();

/// The payloads of issue 11 that aborted a node, for `target`: a valid sample under header
/// `00 07 00 00`, the sample 0xFF-filled (header and body), the body 0xFF-filled under a valid
/// header, each boolean set to 0x02 and to 0xFF, the sample truncated to its header, an empty one.
/// None may be accepted: kMalformed for a type with booleans, kMalformed or kRejected otherwise.
std::vector<Bytes> KnownBadPayloads(const WireTarget& target);

/// Mutates a valid payload: bit flips, byte runs, truncation, extension, encapsulation header
/// variants, 0xFF / 0x00 fills, random lengths, special numbers at aligned offsets (NaN, Inf,
/// 1e300, huge lengths). Deterministic for a given generator state.
class Mutator {
 public:
  explicit Mutator(std::uint64_t seed);
  Bytes Mutate(const Bytes& seed_payload);

 private:
  std::uint64_t Next();
  std::size_t Below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(Next() % n); }
  void MutateOnce(Bytes& b);
  std::uint64_t state_;
};

std::string Hex(const Bytes& b, std::size_t max_bytes = 96);

}  // namespace teleop::fuzz

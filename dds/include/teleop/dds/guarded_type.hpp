#pragma once
// A DDS type support that no bytes from the wire can crash. fastddsgen's deserialize() catches
// only NotEnoughMemoryException: a wrong encapsulation header (`00 07 00 00`) or a boolean byte
// that is neither 0 nor 1 throws BadParamException through Fast DDS's listener thread and aborts
// the process. GuardedType checks the encapsulation, catches every exception, and reports the
// sample as not deserialisable, so Fast DDS drops it; each drop is counted (MalformedSamples).

#include <fastdds/dds/topic/TopicDataType.hpp>

#include <atomic>
#include <cstdint>

namespace teleop::dds {

/// Samples dropped in this process because their bytes did not decode (all topics).
std::uint64_t MalformedSamples() noexcept;
void CountMalformedSample() noexcept;

/// True when the 4-byte encapsulation header is plain CDR (big or little endian), options 0.
inline bool IsPlainCdrHeader(const unsigned char* data, std::uint32_t length) noexcept {
  return length >= 4 && data[0] == 0x00 && (data[1] == 0x00 || data[1] == 0x01);
}

template <typename Generated>
class GuardedType final : public Generated {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    if (payload == nullptr || payload->data == nullptr ||
        !IsPlainCdrHeader(payload->data, payload->length)) {
      CountMalformedSample();
      return false;
    }
    try {
      if (Generated::deserialize(payload, data)) return true;
    } catch (...) {
      // Fall through: malformed.
    }
    CountMalformedSample();
    return false;
  }
};

}  // namespace teleop::dds

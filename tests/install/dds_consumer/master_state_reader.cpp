// Reads MasterState samples (rt/teleop/master/state) through the installed teleop::dds, from a
// master_node that ctest Install.DdsConsumer starts: usage DOMAIN COUNT TIMEOUT_S. Exits 0 when
// COUNT samples came with increasing seq (the topic is best effort: a gap may happen, a step back
// may not) and finite positions within 1 m.
#include <teleop/dds/participant.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: master_state_reader DOMAIN COUNT TIMEOUT_S\n");
    return 2;
  }
  teleop::dds::DdsConfig config;
  config.domain = std::atoi(argv[1]);
  const int count = std::atoi(argv[2]);
  const double timeout_s = std::atof(argv[3]);
  try {
    teleop::dds::Participant participant(config, "master_state_reader");
    auto reader = participant.MakeReader<teleop_msgs::msg::MasterState>();
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    teleop_msgs::msg::MasterState sample;
    int received = 0;
    std::uint64_t first = 0, last = 0;
    while (received < count && std::chrono::steady_clock::now() < deadline) {
      if (!reader->WaitTake(sample, 0.1)) continue;
      if (received > 0 && sample.seq() <= last) {
        std::fprintf(stderr, "seq went from %llu to %llu\n", static_cast<unsigned long long>(last),
                     static_cast<unsigned long long>(sample.seq()));
        return 1;
      }
      for (double x : sample.position()) {
        if (!std::isfinite(x) || std::abs(x) > 1.0) {
          std::fprintf(stderr, "position %g m: not finite or outside 1 m\n", x);
          return 1;
        }
      }
      if (received == 0) first = sample.seq();
      last = sample.seq();
      ++received;
    }
    std::printf("%d MasterState samples, seq %llu..%llu, last position %.6f %.6f %.6f m\n",
                received, static_cast<unsigned long long>(first),
                static_cast<unsigned long long>(last), sample.position()[0], sample.position()[1],
                sample.position()[2]);
    return received == count ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "master_state_reader: %s\n", e.what());
    return 1;
  }
}

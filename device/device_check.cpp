// build/bin/teleop_device_check PLUGIN.so [--config FILE] [--cycles N] [--expect-name NAME]
//   [--expect-max-force N]: loads a device plugin through the C ABI (PluginDevice), prints its
// name and limits, and steps it N cycles at 1 ms of device time (not real time) with a constant
// 0.5 N push along x, engaged: every state must be finite, every call must succeed, the handle
// must move, and a non-finite force must be refused. Exit 0 when all holds, 1 otherwise.
#include <teleop/device/plugin_device.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <string>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: %s PLUGIN.so [--config FILE] [--cycles N] [--expect-name NAME] "
                 "[--expect-max-force N]\n",
                 argv[0]);
    return 2;
  }
  std::string plugin = argv[1], config, expect_name;
  long cycles = 1000;
  double expect_max_force = 0.0;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--config")
      config = argv[i + 1];
    else if (key == "--cycles")
      cycles = std::atol(argv[i + 1]);
    else if (key == "--expect-name")
      expect_name = argv[i + 1];
    else if (key == "--expect-max-force")
      expect_max_force = std::atof(argv[i + 1]);
    else {
      std::fprintf(stderr, "teleop_device_check: unknown option %s\n", key.c_str());
      return 2;
    }
  }
  try {
    namespace dev = teleop::device;
    dev::PluginDevice device(plugin, config);
    const dev::DeviceLimits limits = device.Limits();
    std::printf("plugin %s: name '%s', max_force %g N\n", plugin.c_str(), device.Name().c_str(),
                limits.max_force);
    int failures = 0;
    if (!expect_name.empty() && device.Name() != expect_name) {
      std::printf("FAIL name: expected '%s', found '%s'\n", expect_name.c_str(),
                  device.Name().c_str());
      ++failures;
    }
    if (expect_max_force > 0.0 && limits.max_force != expect_max_force) {
      std::printf("FAIL max_force: expected %g N, found %g N\n", expect_max_force,
                  limits.max_force);
      ++failures;
    }
    dev::DeviceState state, first;
    const std::int64_t t0 = 1'000'000'000;
    for (long k = 0; k < cycles; ++k) {
      const auto rc = device.Read(t0 + k * 1'000'000, state);
      if (k == 0) first = state;
      if (rc != dev::DeviceResult::kOk || !state.position.allFinite() ||
          !state.velocity.allFinite()) {
        std::printf("FAIL read at cycle %ld: %s %s\n", k, dev::ToString(rc), device.LastError());
        return 1;
      }
      const auto wc = device.WriteForce(teleop::core::Vec3(0.5, 0.0, 0.0), dev::kEngaged);
      if (wc != dev::DeviceResult::kOk) {
        std::printf("FAIL write at cycle %ld: %s %s\n", k, dev::ToString(wc), device.LastError());
        return 1;
      }
    }
    const double moved = (state.position - first.position).norm();
    std::printf("%ld cycles: moved %g m, last position [%g, %g, %g] m\n", cycles, moved,
                state.position.x(), state.position.y(), state.position.z());
    if (!(moved > 0.0)) {
      std::printf("FAIL: the handle did not move under 0.5 N\n");
      ++failures;
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (device.WriteForce(teleop::core::Vec3(nan, 0.0, 0.0), dev::kEngaged) ==
        dev::DeviceResult::kOk) {
      std::printf("FAIL: a non-finite force was accepted\n");
      ++failures;
    } else {
      std::printf("non-finite force refused: %s\n", device.LastError());
    }
    device.WriteForce(teleop::core::Vec3::Zero(), 0);
    return failures == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
}

#include <teleop/dds/log_format.hpp>
#include <teleop/dds/node_main.hpp>
#include <teleop/dds/security.hpp>
#include <teleop/dds/topics.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/rt/signals.hpp>

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>

#ifndef CLONE_NEWTIME
#define CLONE_NEWTIME 0x00000080
#endif

namespace teleop::dds {

namespace {

// TELEOP_MONOTONIC_OFFSET_S=N (integer seconds): this process enters a new time namespace whose
// CLOCK_MONOTONIC reads N s more than the parent's (a node "on another host", docs/dds.md
// "Clocks"). Done first, while the process is single-threaded (setns requires it). Returns "" or
// the error; `offset_s` is set when the variable is.
std::string EnterTimeNamespaceFromEnvironment(std::optional<long long>& offset_s) {
  const char* text = std::getenv(kMonotonicOffsetVariable);
  if (text == nullptr || *text == '\0') return "";
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || value < -1'000'000 || value > 1'000'000) {
    return std::string(kMonotonicOffsetVariable) +
           ": expected an integer number of seconds in [-1000000, 1000000], found '" + text + "'";
  }
  offset_s = value;
  auto fail = [&](const std::string& what) {
    return std::string(kMonotonicOffsetVariable) + "=" + text + ": " + what + ": " +
           std::strerror(errno) +
           " (a time namespace needs Linux >= 5.6 and CAP_SYS_ADMIN, i.e. root; a negative offset "
           "must keep CLOCK_MONOTONIC >= 0)";
  };
  if (unshare(CLONE_NEWTIME) != 0) return fail("unshare(CLONE_NEWTIME)");
  {
    const int fd = open("/proc/self/timens_offsets", O_WRONLY | O_CLOEXEC);
    if (fd < 0) return fail("open /proc/self/timens_offsets");
    char line[64];
    const int n = std::snprintf(line, sizeof(line), "monotonic %lld 0\n", value);
    const bool written = write(fd, line, static_cast<std::size_t>(n)) == n;
    const int saved = errno;
    close(fd);
    errno = saved;
    if (!written) return fail("write /proc/self/timens_offsets");
  }
  const int ns = open("/proc/self/ns/time_for_children", O_RDONLY | O_CLOEXEC);
  if (ns < 0) return fail("open /proc/self/ns/time_for_children");
  const int rc = setns(ns, CLONE_NEWTIME);
  const int saved = errno;
  close(ns);
  errno = saved;
  if (rc != 0) return fail("setns(time_for_children)");
  return "";
}

// `--log-format json`: one JSON object per line on stderr (JsonLogLine), for log collectors.
class JsonLineSink final : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    const auto ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(msg.time.time_since_epoch()).count();
    const auto level = spdlog::level::to_string_view(msg.level);
    std::string line = JsonLogLine(static_cast<std::int64_t>(ns), LogNodeName(),
                                   std::string_view(level.data(), level.size()),
                                   std::string_view(msg.payload.data(), msg.payload.size()));
    line += '\n';
    std::fwrite(line.data(), 1, line.size(), stderr);
  }
  void flush_() override { std::fflush(stderr); }
};

// `%*` in a text pattern: the node of the thread that logged (LogNodeName).
class LogNodeFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg&, const std::tm&, spdlog::memory_buf_t& out) override {
    const std::string_view name = LogNodeName();
    out.append(name.data(), name.data() + name.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<LogNodeFlag>();
  }
};

}  // namespace

void RequestStop() noexcept { rt::RequestStop(); }

namespace {
void LogRealtime(const rt::RealtimeOutcome& outcome) {
  for (const std::string& line : outcome.applied) spdlog::info("real-time: {}", line);
  for (const std::string& line : outcome.refused) spdlog::warn("real-time: {}", line);
}
}  // namespace

void NodeContext::EnterLoop() const {
  if (!realtime.enabled) return;
  LogRealtime(rt::ApplyLoopRealtime(realtime, realtime_limits));
}

bool NodeContext::ShouldStop(std::int64_t now_ns) const noexcept {
  if (rt::StopRequested()) return true;
  return duration_s > 0.0 && static_cast<double>(now_ns - start_ns) * 1e-9 >= duration_s;
}

int RunNodeMain(int argc, char** argv, const std::string& node_name, const std::string& description,
                const std::function<int(const NodeContext&)>& body, const NodeOptions& options) {
  std::optional<long long> monotonic_offset;
  if (const std::string problem = EnterTimeNamespaceFromEnvironment(monotonic_offset);
      !problem.empty()) {
    std::fprintf(stderr, "%s: %s\n", node_name.c_str(), problem.c_str());
    return 2;
  }
  CLI::App app{description, node_name};
  std::string config_path;
  std::optional<int> domain;
  std::optional<std::string> name_space;
  bool udp_only = false;
  bool shared_memory = false;
  double duration = 0.0;
  std::string log_level = "info";
  LogFormat log_format = LogFormat::kText;
  std::optional<int> slave_id;
  std::optional<std::string> secure_dir;
  bool realtime = false;
  std::optional<int> rt_priority, rt_dds_priority, rt_cpu;
  app.add_option("-c,--config", config_path, "YAML configuration file (config/*.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("-d,--domain", domain, "DDS domain id, overrides dds.domain")
      ->check(CLI::Range(0, 232));
  app.add_option("-n,--namespace", name_space,
                 "Topic namespace after rt/, overrides dds.namespace");
  auto* udp_flag =
      app.add_flag("--udp-only", udp_only, "UDPv4 over loopback only (sets dds.udp_only: true)");
  app.add_flag("--shared-memory", shared_memory,
               "add the shared-memory transport (sets dds.udp_only: false)")
      ->excludes(udp_flag);
  app.add_option("--secure", secure_dir,
                 "DDS Security with the keystore DIR of `teleop keys create` (sets "
                 "dds.security_dir; docs/security.md)");
  app.add_option("--duration", duration, "Stop after this many seconds (0: until SIGINT/SIGTERM)")
      ->check(CLI::Validator(
          [](std::string& input) -> std::string {
            // CLI11's NonNegativeNumber lets NaN through (a node that never ends).
            double value = 0.0;
            const bool ok = CLI::detail::lexical_cast(input, value) && std::isfinite(value) &&
                            value >= 0.0 && value <= 1e6;
            return ok ? std::string() : "expected a finite number in [0, 1e+06] s, found " + input;
          },
          "FINITE in [0, 1e+06] s"));
  app.add_flag("--realtime", realtime,
               "real-time options of the `realtime` section (sets realtime.enabled: true; "
               "docs/realtime.md)");
  app.add_option(
         "--rt-priority", rt_priority,
         "SCHED_FIFO priority of the loop thread, 0: SCHED_OTHER (realtime.<node>.priority)")
      ->check(CLI::Range(0, 99));
  app.add_option("--rt-dds-priority", rt_dds_priority,
                 "SCHED_FIFO priority of the DDS threads (realtime.<node>.dds_priority)")
      ->check(CLI::Range(0, 99));
  app.add_option("--rt-cpu", rt_cpu, "CPU of the loop thread, -1: any (realtime.<node>.cpu)")
      ->check(CLI::Range(-1, 1023));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  std::string log_format_name = "text";
  app.add_option("--log-format", log_format_name,
                 "text (default) or json: one JSON object per line on stderr with time (UTC), "
                 "node, level and message, for a log collector")
      ->check(CLI::IsMember({"text", "json"}));
  if (options.slave_id) {
    app.add_option("--slave-id", slave_id,
                   "The `slaves` entry to run, by its id (default: the first entry)");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  if (log_format_name == "json") log_format = LogFormat::kJson;
  SetProcessLogNode(node_name);
  std::shared_ptr<spdlog::logger> logger;
  if (log_format == LogFormat::kJson) {
    logger = std::make_shared<spdlog::logger>(node_name, std::make_shared<JsonLineSink>());
    spdlog::register_logger(logger);
  } else {
    logger = spdlog::stderr_color_mt(node_name);
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    formatter->add_flag<LogNodeFlag>('*').set_pattern("[%H:%M:%S.%e] [%*] [%^%l%$] %v");
    logger->set_formatter(std::move(formatter));
  }
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(log_level));

  NodeContext context;
  try {
    if (!config_path.empty()) context.config = config::LoadConfigFile(config_path);
    if (domain) context.config.dds.domain = *domain;
    if (name_space) context.config.dds.name_space = *name_space;
    if (udp_only) context.config.dds.udp_only = true;
    if (shared_memory) context.config.dds.udp_only = false;
    std::string& security_dir = context.config.dds.security_dir;
    if (!security_dir.empty() && !config_path.empty() && security_dir[0] != '/') {
      // From the file: relative to the file's directory.
      security_dir = (std::filesystem::absolute(config_path).parent_path() / security_dir).string();
    }
    if (secure_dir) {
      if (secure_dir->empty())
        throw config::ConfigError("--secure: expected a directory, found ''");
      security_dir = std::filesystem::absolute(*secure_dir).lexically_normal().string();
    }
    if (!security_dir.empty() && !std::filesystem::is_directory(security_dir)) {
      throw config::ConfigError(
          "dds.security_dir (--secure): expected a keystore directory of "
          "`teleop keys create`, found '" +
          security_dir + "' (not a directory)");
    }
    // The command line may have changed them: the rule LoadConfig applies (dds/settings.hpp).
    core::ProblemList dds_problems;
    dds_problems.Append("dds", Validate(context.config.dds));
    if (!dds_problems.empty()) {
      throw config::ConfigError(core::ParameterError(dds_problems.problems()).what());
    }
    if (options.slave_id) {
      const auto& slaves = context.config.slaves;
      if (slaves.empty()) {
        throw config::ConfigError("slaves: expected at least one entry for slave_node, found none");
      }
      context.slave_index = 0;
      if (slave_id) {
        context.slave_index = -1;
        std::string known;
        for (std::size_t i = 0; i < slaves.size(); ++i) {
          if (slaves[i].id == *slave_id) context.slave_index = static_cast<int>(i);
          known += (i ? ", " : "") + std::to_string(slaves[i].id);
        }
        if (context.slave_index < 0) {
          throw config::ConfigError("--slave-id " + std::to_string(*slave_id) +
                                    ": no entry with this id in `slaves` (ids: " + known +
                                    "); pick one of them or add the entry to the file");
        }
      }
    }
    CheckRealtimeTypes();
    // Real-time options: the file's, then the flags.
    config::RealtimeConfig& rtc = context.config.realtime;
    if (realtime) rtc.enabled = true;
    if (const config::RealtimeNodeConfig* mine = config::RealtimeFor(rtc, node_name)) {
      context.realtime.enabled = rtc.enabled;
      context.realtime.lock_memory = rtc.lock_memory;
      context.realtime.loop_priority = rt_priority.value_or(mine->priority);
      context.realtime.dds_priority = rt_dds_priority.value_or(mine->dds_priority);
      context.realtime.cpu = rt_cpu.value_or(mine->cpu);
      const std::string prefix =
          (rt_priority || rt_dds_priority || rt_cpu) ? "--rt-* / realtime.<node>." : "realtime.";
      const std::string problem = rt::CheckRealtimeRequest(context.realtime, prefix);
      if (!problem.empty()) throw config::ConfigError(problem);
      if (options.dds_threads_sched_other && context.realtime.enabled &&
          context.realtime.dds_priority > 0) {
        spdlog::info(
            "real-time: the DDS threads stay SCHED_OTHER in this process (dds_priority {} not "
            "applied: several participants in one process livelocked at SCHED_FIFO; "
            "docs/realtime.md)",
            context.realtime.dds_priority);
        context.realtime.dds_priority = 0;
      }
    }
  } catch (const config::ConfigError& e) {
    spdlog::error("bad configuration: {}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  if (monotonic_offset) {
    spdlog::info("own time namespace: CLOCK_MONOTONIC {:+} s from the parent's ({})",
                 *monotonic_offset, kMonotonicOffsetVariable);
  }
  context.node_name = node_name;
  context.config_path = config_path;
  context.duration_s = duration;
  context.start_ns = rt::MonotonicNs();
  rt::InstallStopHandlers();
  if (context.realtime.enabled) {
    // Before the participant exists: the threads Fast DDS creates inherit this thread's policy.
    context.realtime_limits = rt::ReadRealtimeLimits();
    LogRealtime(rt::ApplyProcessRealtime(context.realtime, context.realtime_limits));
  }
  spdlog::info("starting: domain {}, namespace '{}', transport {}, config {}, security {}",
               context.config.dds.domain, context.config.dds.name_space,
               context.config.dds.udp_only ? "udp-only" : "shm+udp",
               config_path.empty() ? "<defaults>" : config_path,
               context.config.dds.security_dir.empty()
                   ? "off"
                   : "on (" + context.config.dds.security_dir + ")");
  try {
    const int code = body(context);
    spdlog::info("stopped");
    return code;
  } catch (const config::ConfigError& e) {
    spdlog::error("bad configuration: {}", e.what());
    return 2;
  } catch (const SecurityError& e) {
    spdlog::error("refusing to start: DDS Security: {}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("fatal: {}", e.what());
    return 1;
  }
}

}  // namespace teleop::dds

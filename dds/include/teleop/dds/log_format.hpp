#pragma once
// The nodes' log lines (`--log-format text|json`, dds/src/node_main.cpp). Logging happens in
// setup, in the reporter threads and at shutdown, never in a 1 kHz loop.

#include <cstdint>
#include <string>
#include <string_view>

namespace teleop::dds {

enum class LogFormat { kText, kJson };

/// `s` as the body of a JSON string (RFC 8259: `"`, `\` and control characters escaped; bytes
/// >= 0x80 passed through, the messages are UTF-8).
std::string JsonEscape(std::string_view s);

/// One log record as one JSON object on one line (no newline):
/// `{"time":"2026-12-16T15:10:04.123456Z","node":"master_node","level":"info","message":"..."}`.
/// time_ns: CLOCK_REALTIME in ns since the Unix epoch, printed in UTC with microseconds.
std::string JsonLogLine(std::int64_t time_ns, std::string_view node, std::string_view level,
                        std::string_view message);

/// The node a log line names: the calling thread's (ScopedLogNode), else the process's (the
/// program's name, set by RunNodeMain). setup_node runs several nodes in one process, each on its
/// own threads, and its lines still name the node that logged them.
std::string_view LogNodeName() noexcept;
/// The process's default for LogNodeName (RunNodeMain sets it to the program's name).
void SetProcessLogNode(std::string name);

/// Names the node of the calling thread's log lines while it lives; `name` must outlive it (the
/// NodeContext's node_name). Nested scopes restore the outer name.
class ScopedLogNode {
 public:
  explicit ScopedLogNode(const std::string& name) noexcept;
  ~ScopedLogNode();
  ScopedLogNode(const ScopedLogNode&) = delete;
  ScopedLogNode& operator=(const ScopedLogNode&) = delete;

 private:
  const std::string* previous_;
};

}  // namespace teleop::dds

#include <teleop/dds/log_format.hpp>

#include <cstdio>
#include <ctime>

namespace teleop::dds {

std::string JsonEscape(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 8);
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", static_cast<unsigned char>(c));
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string JsonLogLine(std::int64_t time_ns, std::string_view node, std::string_view level,
                        std::string_view message) {
  std::int64_t seconds = time_ns / 1'000'000'000;
  std::int64_t rest_ns = time_ns % 1'000'000'000;
  if (rest_ns < 0) {
    rest_ns += 1'000'000'000;
    --seconds;
  }
  const std::time_t t = static_cast<std::time_t>(seconds);
  std::tm utc{};
  gmtime_r(&t, &utc);
  char stamp[48];
  std::snprintf(stamp, sizeof(stamp), "%04d-%02d-%02dT%02d:%02d:%02d.%06dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(rest_ns / 1000));
  std::string line = "{\"time\":\"";
  line += stamp;
  line += "\",\"node\":\"";
  line += JsonEscape(node);
  line += "\",\"level\":\"";
  line += JsonEscape(level);
  line += "\",\"message\":\"";
  line += JsonEscape(message);
  line += "\"}";
  return line;
}

namespace {
// Set once by RunNodeMain before any thread is started; read afterwards only.
std::string& ProcessLogNode() {
  static std::string name;
  return name;
}
thread_local const std::string* t_log_node = nullptr;
}  // namespace

std::string_view LogNodeName() noexcept {
  return t_log_node != nullptr ? std::string_view(*t_log_node) : std::string_view(ProcessLogNode());
}
void SetProcessLogNode(std::string name) { ProcessLogNode() = std::move(name); }

ScopedLogNode::ScopedLogNode(const std::string& name) noexcept : previous_(t_log_node) {
  t_log_node = &name;
}
ScopedLogNode::~ScopedLogNode() { t_log_node = previous_; }

}  // namespace teleop::dds

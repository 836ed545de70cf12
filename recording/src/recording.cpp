#include <teleop/recording/recording.hpp>

#include <fcntl.h>
#include <unistd.h>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

namespace teleop::recording {
namespace {

std::string Errno() { return std::strerror(errno); }

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

bool OneLine(const std::string& text) { return text.find_first_of("\r\n") == std::string::npos; }

void SyncDirectoryOf(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash + 1);
  const int fd = ::open(dir.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

std::string Trim(const std::string& text) {
  const std::size_t first = text.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const std::size_t last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

// Parses a whole field as a double; false when it is not a number.
bool ParseNumber(const std::string& field, double& value) {
  const std::string text = Trim(field);
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size();
}

}  // namespace

RecordingWriter::RecordingWriter(std::string path, RecordingMetadata metadata, double flush_period)
    : path_(std::move(path)), flush_period_(flush_period) {
  if (!(std::isfinite(metadata.rate_hz) && metadata.rate_hz > 0.0)) {
    throw RecordingError(path_ + ": metadata rate_hz: expected a finite rate > 0 Hz, found " +
                         core::FormatNumber(metadata.rate_hz));
  }
  if (!(std::isfinite(flush_period) && flush_period >= 0.0)) {
    throw RecordingError(path_ + ": flush_period: expected a finite time >= 0 s, found " +
                         core::FormatNumber(flush_period));
  }
  if (metadata.date.empty()) metadata.date = UtcNow();
  bool clean = OneLine(metadata.date) && OneLine(metadata.source);
  for (const auto& [key, value] : metadata.extra) {
    clean = clean && OneLine(key) && OneLine(value) && !key.empty() &&
            key.find(':') == std::string::npos;
  }
  if (!clean) {
    throw RecordingError(path_ +
                         ": metadata: expected one-line values (and keys without ':'), "
                         "found a line break");
  }
  file_ = std::fopen(partial_path().c_str(), "w");
  if (!file_) throw RecordingError(partial_path() + ": cannot create: " + Errno());
  std::fprintf(file_,
               "%s\n# rate_hz: %.17g\n# units: time=s position=m\n# date: %s\n"
               "# source: %s\n",
               kMagic, metadata.rate_hz, metadata.date.c_str(), metadata.source.c_str());
  for (const auto& [key, value] : metadata.extra) {
    std::fprintf(file_, "# %s: %s\n", key.c_str(), value.c_str());
  }
  std::fprintf(file_, "t,x,y,z\n");
  Flush(true);
}

RecordingWriter::~RecordingWriter() {
  if (file_) std::fclose(file_);  // Leaves FILE.partial: flushed up to the last flush period.
}

void RecordingWriter::Flush(bool sync) {
  if (std::fflush(file_) != 0) throw RecordingError(partial_path() + ": write failed: " + Errno());
  if (sync && ::fsync(::fileno(file_)) != 0) {
    throw RecordingError(partial_path() + ": fsync failed: " + Errno());
  }
}

void RecordingWriter::Append(const core::DemonstrationSample& sample) {
  if (!file_) throw RecordingError(path_ + ": append after Finalise()");
  if (!std::isfinite(sample.time) || !sample.position.allFinite()) {
    throw RecordingError(
        path_ + ": sample " + std::to_string(count_) + ": expected finite t, x, y, z, found t = " +
        core::FormatNumber(sample.time) + ", position " + core::FormatVector(sample.position));
  }
  if (count_ > 0 && !(sample.time > last_time_)) {
    throw RecordingError(path_ + ": sample " + std::to_string(count_) + ": t: expected > " +
                         core::FormatNumber(last_time_) + " s (the previous sample), found " +
                         core::FormatNumber(sample.time));
  }
  if (count_ == 0) last_flush_time_ = sample.time;
  std::fprintf(file_, "%.9f,%.9g,%.9g,%.9g\n", sample.time, sample.position.x(),
               sample.position.y(), sample.position.z());
  last_time_ = sample.time;
  ++count_;
  if (sample.time - last_flush_time_ >= flush_period_) {
    Flush(false);  // To the kernel: survives a crash of this process.
    last_flush_time_ = sample.time;
  }
}

void RecordingWriter::Finalise() {
  if (!file_) throw RecordingError(path_ + ": Finalise() called twice");
  if (count_ < 2) {
    throw RecordingError(path_ + ": expected at least 2 samples to finalise, found " +
                         std::to_string(count_) + " (left as " + partial_path() + ")");
  }
  Flush(true);
  if (std::fclose(file_) != 0) {
    file_ = nullptr;
    throw RecordingError(partial_path() + ": close failed: " + Errno());
  }
  file_ = nullptr;
  if (std::rename(partial_path().c_str(), path_.c_str()) != 0) {
    throw RecordingError(partial_path() + ": cannot rename to " + path_ + ": " + Errno());
  }
  SyncDirectoryOf(path_);
}

void WriteRecording(const std::string& path, const Recording& recording) {
  RecordingWriter writer(path, recording.metadata, 1e9);
  for (const auto& sample : recording.samples) writer.Append(sample);
  writer.Finalise();
}

Recording ReadRecording(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RecordingError(path + ": cannot open: " + Errno());
  std::ostringstream text;
  text << in.rdbuf();
  return ParseRecording(text.str(), path);
}

Recording ParseRecording(const std::string& text, const std::string& origin) {
  Recording recording;
  std::istringstream in(text);
  std::string line;
  std::size_t number = 0;
  auto fail = [&](const std::string& what) {
    throw RecordingError(origin + ":" + std::to_string(number) + ": " + what);
  };
  if (!std::getline(in, line)) {
    number = 1;
    fail(std::string("expected the header line '") + kMagic + "', found an empty file");
  }
  number = 1;
  if (Trim(line) != kMagic) {
    fail(std::string("expected the header line '") + kMagic + "', found '" + line + "'");
  }
  bool have_rate = false, have_units = false, have_columns = false;
  while (std::getline(in, line)) {
    ++number;
    if (line.rfind('#', 0) != 0) {
      if (Trim(line) != "t,x,y,z") {
        fail("expected the column line 't,x,y,z' after the '#' header, found '" + line + "'");
      }
      have_columns = true;
      break;
    }
    const std::string body = line.substr(1);
    const std::size_t colon = body.find(':');
    if (colon == std::string::npos) fail("expected '# key: value', found '" + line + "'");
    const std::string key = Trim(body.substr(0, colon));
    const std::string value = Trim(body.substr(colon + 1));
    if (key == "rate_hz") {
      double rate = 0.0;
      if (!ParseNumber(value, rate) || !std::isfinite(rate) || rate <= 0.0) {
        fail("rate_hz: expected a finite rate > 0 Hz, found '" + value + "'");
      }
      recording.metadata.rate_hz = rate;
      have_rate = true;
    } else if (key == "units") {
      if (value != "time=s position=m") {
        fail("units: expected 'time=s position=m', found '" + value + "'");
      }
      have_units = true;
    } else if (key == "date") {
      recording.metadata.date = value;
    } else if (key == "source") {
      recording.metadata.source = value;
    } else {
      recording.metadata.extra[key] = value;
    }
  }
  if (!have_columns) fail("expected the column line 't,x,y,z', found the end of the file");
  if (!have_rate) fail("header: expected a '# rate_hz: ...' line, found none");
  if (!have_units) fail("header: expected a '# units: time=s position=m' line, found none");

  static const char* const kFields[] = {"t", "x", "y", "z"};
  while (std::getline(in, line)) {
    ++number;
    if (Trim(line).empty()) continue;
    double values[4];
    std::size_t start = 0;
    for (int field = 0; field < 4; ++field) {
      const std::size_t comma = line.find(',', start);
      const bool last = field == 3;
      if (!last && comma == std::string::npos) {
        fail("expected 4 fields t,x,y,z, found " + std::to_string(field + 1) + " in '" + line +
             "'");
      }
      if (last && comma != std::string::npos) {
        fail("expected 4 fields t,x,y,z, found more in '" + line + "'");
      }
      const std::string item = line.substr(start, last ? std::string::npos : comma - start);
      if (!ParseNumber(item, values[field]) || !std::isfinite(values[field])) {
        fail(std::string("field ") + kFields[field] + ": expected a finite number (" +
             (field == 0 ? "s" : "m") + "), found '" + Trim(item) + "'");
      }
      start = comma + 1;
    }
    if (!recording.samples.empty() && !(values[0] > recording.samples.back().time)) {
      fail("field t: expected > " + core::FormatNumber(recording.samples.back().time) +
           " s (the previous sample), found " + core::FormatNumber(values[0]));
    }
    recording.samples.push_back({values[0], core::Vec3(values[1], values[2], values[3])});
  }
  if (recording.samples.size() < 2) {
    fail("expected at least 2 samples, found " + std::to_string(recording.samples.size()));
  }
  return recording;
}

}  // namespace teleop::recording

#pragma once
// Recordings of demonstrated motions (section VI.C), format in docs/recording.md: a text file
// with a '#' metadata header and one "t,x,y,z" line per sample (s, m).
//
// RecordingWriter writes FILE.partial, flushes it every `flush_period` seconds of samples so that
// a crash loses at most that much, and Finalise() fsyncs and renames it to FILE atomically.
// ReadRecording refuses a bad file (wrong header, empty, one sample, non-finite values,
// non-increasing time) with a RecordingError naming the file, the line, the field, the expected
// and the found value.

#include <teleop/core/demonstration.hpp>

#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace teleop::recording {

/// First line of every recording.
inline constexpr const char* kMagic = "# teleop-recording 1";

class RecordingError : public std::runtime_error {
 public:
  explicit RecordingError(const std::string& message) : std::runtime_error(message) {}
};

struct RecordingMetadata {
  double rate_hz = 100.0;  ///< Nominal sampling rate, Hz (> 0).
  std::string date;        ///< ISO 8601 UTC; the writer fills in the current time when empty.
  std::string source;      ///< Who or what demonstrated (free text, one line).
  /// Further "key: value" header lines, kept as they are.
  std::map<std::string, std::string> extra;
};

struct Recording {
  RecordingMetadata metadata;
  std::vector<core::DemonstrationSample> samples;
};

class RecordingWriter {
 public:
  /// Creates `path`.partial and writes the header. Throws RecordingError if it cannot.
  RecordingWriter(std::string path, RecordingMetadata metadata, double flush_period = 0.1);
  /// Without Finalise() (a crash, an exception) the .partial file stays for inspection.
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Appends a sample; refuses non-finite values and time not after the previous sample.
  void Append(const core::DemonstrationSample& sample);
  /// Flushes, fsyncs, closes and renames FILE.partial to FILE. Needs at least two samples.
  void Finalise();
  const std::string& path() const { return path_; }
  std::string partial_path() const { return path_ + ".partial"; }

 private:
  void Flush(bool sync);
  std::string path_;
  std::FILE* file_ = nullptr;
  double flush_period_;
  double last_flush_time_ = 0.0;
  double last_time_ = 0.0;
  std::size_t count_ = 0;
};

/// Writes a whole recording through RecordingWriter (atomic).
void WriteRecording(const std::string& path, const Recording& recording);
/// Reads and validates a recording file.
Recording ReadRecording(const std::string& path);
/// Same from text; `origin` names the source in error messages.
Recording ParseRecording(const std::string& text, const std::string& origin);

}  // namespace teleop::recording

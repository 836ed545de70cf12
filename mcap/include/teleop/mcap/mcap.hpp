#pragma once
// MCAP files (https://mcap.dev/spec, format version 0): our own writer and reader, no vendored
// code. Layout and crash behaviour in docs/recording.md ("MCAP recordings").
//
// McapWriter writes the magic and the Header at once, then Schema and Channel records in the data
// section as they are added, and messages into chunks (optionally zstd or lz4 compressed, CRC32
// of the uncompressed records) that are written whole, each followed by its message indexes, with
// one write(2) per chunk: a SIGKILLed writer leaves a file that a streaming reader reads up to
// the last chunk written (the open chunk, at most `chunk_duration_ns` or `chunk_bytes` of data, is
// lost). Close() adds DataEnd (with the data section's CRC), the summary (schemas, channels,
// metadata indexes, chunk indexes, statistics), the summary offsets and the footer.
//
// ReadMcap reads a whole file, verifies every CRC and the indexes against the records, and
// reports a file cut short after its last complete record as `complete == false` (no throw).
// Setup and I/O errors throw McapError naming the file, the offset, the expected and the found
// value. Not real-time: both allocate.

#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace teleop::mcap {

class McapError : public std::runtime_error {
 public:
  explicit McapError(const std::string& message) : std::runtime_error(message) {}
};

enum class Compression { kNone, kZstd, kLz4 };
/// "", "zstd", "lz4" (the names in the Chunk record).
const char* CompressionName(Compression c);
/// "none" | "zstd" | "lz4"; throws McapError naming `what` otherwise.
Compression ParseCompression(const std::string& text, const std::string& what);

/// Record opcodes of the specification.
enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// zlib's CRC-32 of `size` bytes, continuing from `crc` (0 to start).
std::uint32_t Crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

struct McapWriterOptions {
  std::string profile = "ros2";
  std::string library = "teleop mcap";
  Compression compression = Compression::kZstd;
  /// A chunk is written when its uncompressed records reach this size, bytes.
  std::size_t chunk_bytes = 1u << 20;
  /// ... or when it has been open this long (steady clock, checked by Write and Poll), ns.
  std::int64_t chunk_duration_ns = 1'000'000'000;
};

class McapWriter {
 public:
  /// Creates (truncates) `path` and writes the magic and the Header. Throws McapError.
  McapWriter(const std::string& path, const McapWriterOptions& options);
  /// Close()s; errors are swallowed (call Close() to see them).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Returns the schema id (>= 1); the record goes to the file at once.
  std::uint16_t AddSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);
  /// Returns the channel id; the record goes to the file at once.
  std::uint16_t AddChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding,
                           const std::map<std::string, std::string>& metadata);
  /// A Metadata record in the data section (indexed in the summary).
  void AddMetadata(const std::string& name, const std::map<std::string, std::string>& metadata);
  /// Appends a message to the open chunk; writes the chunk when it is full or old.
  /// `log_time_ns`, `publish_time_ns`: ns (the profile's clock, see docs/recording.md).
  void Write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, const void* data, std::size_t size);
  /// Writes the open chunk if it has been open for chunk_duration_ns (call it periodically).
  void Poll();
  /// Writes the open chunk now.
  void FlushChunk();
  /// Finishes the file (DataEnd, summary, footer). Idempotent.
  void Close();

  std::uint64_t messages_written() const { return message_count_; }
  std::uint32_t chunks_written() const { return static_cast<std::uint32_t>(chunk_indexes_.size()); }

 private:
  struct ChunkIndexEntry {
    std::uint64_t start_time, end_time, offset, length, message_index_length, compressed_size,
        uncompressed_size;
    std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  };
  void WriteRaw(const std::vector<std::uint8_t>& bytes);

  std::string path_;
  McapWriterOptions options_;
  int fd_ = -1;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  bool closed_ = false;
  // Records repeated in the summary, as written.
  std::vector<std::vector<std::uint8_t>> schema_records_, channel_records_;
  std::vector<std::vector<std::uint8_t>> metadata_index_records_;
  std::uint16_t next_schema_id_ = 1, next_channel_id_ = 0;
  // The open chunk.
  std::vector<std::uint8_t> chunk_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::int64_t chunk_opened_ns_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::vector<std::uint8_t> compressed_;
  // Statistics.
  std::vector<ChunkIndexEntry> chunk_indexes_;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t message_count_ = 0, first_time_ = 0, last_time_ = 0;
  std::uint32_t metadata_count_ = 0;
};

// --- Reading ---

struct McapSchema {
  std::uint16_t id = 0;
  std::string name, encoding, data;
};
struct McapChannel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};
struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  std::vector<std::uint8_t> data;
};
struct McapChunkInfo {
  std::uint64_t offset = 0;  ///< Of the Chunk record's opcode in the file.
  std::uint64_t start_time = 0, end_time = 0;
  std::string compression;
  std::size_t messages = 0;
};
struct McapStatistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct McapFile {
  std::string profile, library;
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
  std::vector<McapMessage> messages;  ///< In file order.
  std::vector<McapChunkInfo> chunks;
  bool has_summary = false;
  McapStatistics statistics;  ///< From the summary (when has_summary).
  std::size_t chunk_indexes = 0, message_indexes = 0, summary_offsets = 0;
  /// Footer and closing magic found: the writer finished. Otherwise `stopped` says where and
  /// why the reading stopped (a truncated record at the end).
  bool complete = false;
  std::string stopped;
};

/// Reads and validates `path` (see the header comment). Throws McapError on a bad magic, a CRC
/// mismatch, an unknown compression, a malformed record, or an index that does not match.
McapFile ReadMcap(const std::string& path);
/// The same on bytes in memory (`name` in messages).
McapFile ParseMcap(const std::vector<std::uint8_t>& bytes, const std::string& name);

}  // namespace teleop::mcap

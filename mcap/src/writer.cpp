#include "bytes.hpp"

#include <fcntl.h>
#include <lz4frame.h>
#include <unistd.h>
#include <zlib.h>
#include <zstd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace teleop::mcap {

using detail::Out;

std::uint32_t Crc32(const void* data, std::size_t size, std::uint32_t crc) {
  const auto* p = static_cast<const Bytef*>(data);
  while (size > 0) {
    const auto n = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
    crc = static_cast<std::uint32_t>(crc32(crc, p, n));
    p += n;
    size -= n;
  }
  return crc;
}

const char* CompressionName(Compression c) {
  switch (c) {
    case Compression::kNone:
      return "";
    case Compression::kZstd:
      return "zstd";
    case Compression::kLz4:
      return "lz4";
  }
  return "";
}

Compression ParseCompression(const std::string& text, const std::string& what) {
  if (text == "none" || text.empty()) return Compression::kNone;
  if (text == "zstd") return Compression::kZstd;
  if (text == "lz4") return Compression::kLz4;
  throw McapError(what + ": expected none, zstd or lz4, found '" + text + "'");
}

namespace detail {

void Compress(Compression c, const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>& out) {
  if (c == Compression::kZstd) {
    out.resize(ZSTD_compressBound(in.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 1);
    if (ZSTD_isError(n)) throw McapError(std::string("zstd compression: ") + ZSTD_getErrorName(n));
    out.resize(n);
    return;
  }
  if (c == Compression::kLz4) {
    LZ4F_preferences_t prefs;
    std::memset(&prefs, 0, sizeof prefs);
    prefs.frameInfo.contentSize = in.size();
    out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
    if (LZ4F_isError(n)) throw McapError(std::string("lz4 compression: ") + LZ4F_getErrorName(n));
    out.resize(n);
    return;
  }
  out = in;
}

std::vector<std::uint8_t> Decompress(const std::string& compression, const std::uint8_t* data,
                                     std::size_t length, std::uint64_t size,
                                     const std::string& what) {
  std::vector<std::uint8_t> out(size);
  if (compression.empty()) {
    if (length != size) {
      throw McapError(what + ": uncompressed chunk of " + std::to_string(length) +
                      " bytes, expected uncompressed_size " + std::to_string(size));
    }
    std::memcpy(out.data(), data, length);
    return out;
  }
  if (compression == "zstd") {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), data, length);
    if (ZSTD_isError(n)) throw McapError(what + ": zstd: " + ZSTD_getErrorName(n));
    if (n != size) {
      throw McapError(what + ": zstd gave " + std::to_string(n) + " bytes, expected " +
                      std::to_string(size));
    }
    return out;
  }
  if (compression == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) {
      throw McapError(what + ": lz4: cannot create a decompression context");
    }
    std::size_t done = 0, used = 0;
    std::size_t result = 1;
    while (result != 0 && used < length) {
      std::size_t dst = out.size() - done, src = length - used;
      result = LZ4F_decompress(ctx, out.data() + done, &dst, data + used, &src, nullptr);
      if (LZ4F_isError(result)) {
        LZ4F_freeDecompressionContext(ctx);
        throw McapError(what + ": lz4: " + LZ4F_getErrorName(result));
      }
      done += dst;
      used += src;
      if (dst == 0 && src == 0) break;
    }
    LZ4F_freeDecompressionContext(ctx);
    if (done != size || result != 0) {
      throw McapError(what + ": lz4 gave " + std::to_string(done) + " bytes, expected " +
                      std::to_string(size));
    }
    return out;
  }
  throw McapError(what + ": compression expected '', zstd or lz4, found '" + compression + "'");
}

}  // namespace detail

namespace {
std::int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

McapWriter::McapWriter(const std::string& path, const McapWriterOptions& options)
    : path_(path), options_(options) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw McapError("mcap: cannot create " + path + ": " + std::strerror(errno));
  std::vector<std::uint8_t> bytes(detail::kMagic, detail::kMagic + 8);
  Out out(bytes);
  const std::size_t at = out.BeginRecord(Opcode::kHeader);
  out.Str(options_.profile);
  out.Str(options_.library);
  out.EndRecord(at);
  WriteRaw(bytes);
}

McapWriter::~McapWriter() {
  try {
    Close();
  } catch (...) {
    // Reported by an explicit Close().
  }
  if (fd_ >= 0) ::close(fd_);
}

void McapWriter::WriteRaw(const std::vector<std::uint8_t>& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw McapError("mcap: cannot write " + path_ + ": " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  if (!closed_) data_crc_ = Crc32(bytes.data(), bytes.size(), data_crc_);
  offset_ += bytes.size();
}

std::uint16_t McapWriter::AddSchema(const std::string& name, const std::string& encoding,
                                    const std::string& data) {
  const std::uint16_t id = next_schema_id_++;
  std::vector<std::uint8_t> record;
  Out out(record);
  const std::size_t at = out.BeginRecord(Opcode::kSchema);
  out.U16(id);
  out.Str(name);
  out.Str(encoding);
  out.Str(data);  // bytes: u32 length prefix, like a string.
  out.EndRecord(at);
  WriteRaw(record);
  schema_records_.push_back(std::move(record));
  return id;
}

std::uint16_t McapWriter::AddChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding,
                                     const std::map<std::string, std::string>& metadata) {
  const std::uint16_t id = next_channel_id_++;
  std::vector<std::uint8_t> record;
  Out out(record);
  const std::size_t at = out.BeginRecord(Opcode::kChannel);
  out.U16(id);
  out.U16(schema_id);
  out.Str(topic);
  out.Str(message_encoding);
  out.StrMap(metadata);
  out.EndRecord(at);
  WriteRaw(record);
  channel_records_.push_back(std::move(record));
  channel_counts_[id] = 0;
  return id;
}

void McapWriter::AddMetadata(const std::string& name,
                             const std::map<std::string, std::string>& metadata) {
  std::vector<std::uint8_t> record;
  Out out(record);
  const std::size_t at = out.BeginRecord(Opcode::kMetadata);
  out.Str(name);
  out.StrMap(metadata);
  out.EndRecord(at);
  const std::uint64_t offset = offset_;
  WriteRaw(record);
  ++metadata_count_;
  std::vector<std::uint8_t> index;
  Out iout(index);
  const std::size_t iat = iout.BeginRecord(Opcode::kMetadataIndex);
  iout.U64(offset);
  iout.U64(record.size());
  iout.Str(name);
  iout.EndRecord(iat);
  metadata_index_records_.push_back(std::move(index));
}

void McapWriter::Write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, const void* data, std::size_t size) {
  if (closed_) throw McapError("mcap: Write after Close on " + path_);
  if (channel_id >= next_channel_id_) {
    throw McapError("mcap: channel id expected < " + std::to_string(next_channel_id_) + ", found " +
                    std::to_string(channel_id));
  }
  if (chunk_.empty()) {
    chunk_start_ = chunk_end_ = log_time_ns;
    chunk_opened_ns_ = SteadyNs();
  }
  chunk_index_[channel_id].emplace_back(log_time_ns, chunk_.size());
  Out out(chunk_);
  const std::size_t at = out.BeginRecord(Opcode::kMessage);
  out.U16(channel_id);
  out.U32(sequence);
  out.U64(log_time_ns);
  out.U64(publish_time_ns);
  out.Bytes(data, size);
  out.EndRecord(at);
  chunk_start_ = std::min(chunk_start_, log_time_ns);
  chunk_end_ = std::max(chunk_end_, log_time_ns);
  if (message_count_ == 0) first_time_ = last_time_ = log_time_ns;
  first_time_ = std::min(first_time_, log_time_ns);
  last_time_ = std::max(last_time_, log_time_ns);
  ++message_count_;
  ++channel_counts_[channel_id];
  if (chunk_.size() >= options_.chunk_bytes) {
    FlushChunk();
  } else {
    Poll();
  }
}

void McapWriter::Poll() {
  if (!chunk_.empty() && SteadyNs() - chunk_opened_ns_ >= options_.chunk_duration_ns) FlushChunk();
}

void McapWriter::FlushChunk() {
  if (chunk_.empty()) return;
  const std::uint32_t crc = Crc32(chunk_.data(), chunk_.size());
  detail::Compress(options_.compression, chunk_, compressed_);
  const std::vector<std::uint8_t>& body =
      options_.compression == Compression::kNone ? chunk_ : compressed_;
  std::vector<std::uint8_t> bytes;
  bytes.reserve(body.size() + 128 + 32 * chunk_index_.size());
  Out out(bytes);
  const std::size_t at = out.BeginRecord(Opcode::kChunk);
  out.U64(chunk_start_);
  out.U64(chunk_end_);
  out.U64(chunk_.size());
  out.U32(crc);
  out.Str(CompressionName(options_.compression));
  out.U64(body.size());
  out.Bytes(body.data(), body.size());
  out.EndRecord(at);
  ChunkIndexEntry entry{};
  entry.start_time = chunk_start_;
  entry.end_time = chunk_end_;
  entry.offset = offset_;
  entry.length = bytes.size();
  entry.compressed_size = body.size();
  entry.uncompressed_size = chunk_.size();
  // One MessageIndex per channel of the chunk, right after it.
  for (const auto& [channel, entries] : chunk_index_) {
    entry.message_index_offsets[channel] = offset_ + bytes.size();
    const std::size_t mat = out.BeginRecord(Opcode::kMessageIndex);
    out.U16(channel);
    out.U32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, offset] : entries) {
      out.U64(time);
      out.U64(offset);
    }
    out.EndRecord(mat);
  }
  entry.message_index_length = bytes.size() - entry.length;
  WriteRaw(bytes);  // The chunk and its indexes in one write(2): complete once written.
  chunk_indexes_.push_back(std::move(entry));
  chunk_.clear();
  chunk_index_.clear();
}

void McapWriter::Close() {
  if (closed_) return;
  FlushChunk();
  {
    // DataEnd carries the CRC of every byte before it (magic included).
    std::vector<std::uint8_t> bytes;
    Out out(bytes);
    const std::size_t at = out.BeginRecord(Opcode::kDataEnd);
    out.U32(data_crc_);
    out.EndRecord(at);
    WriteRaw(bytes);
  }
  closed_ = true;
  // Summary: groups of records of one opcode each, with a SummaryOffset per group.
  const std::uint64_t summary_start = offset_;
  std::vector<std::uint8_t> summary;
  Out out(summary);
  std::vector<std::tuple<Opcode, std::uint64_t, std::uint64_t>> groups;
  auto group = [&](Opcode op, const std::vector<std::vector<std::uint8_t>>& records) {
    if (records.empty()) return;
    const std::uint64_t start = summary_start + summary.size();
    for (const auto& r : records) out.Bytes(r.data(), r.size());
    groups.emplace_back(op, start, summary_start + summary.size() - start);
  };
  group(Opcode::kSchema, schema_records_);
  group(Opcode::kChannel, channel_records_);
  std::vector<std::vector<std::uint8_t>> chunk_index_records;
  for (const ChunkIndexEntry& e : chunk_indexes_) {
    std::vector<std::uint8_t> r;
    Out rout(r);
    const std::size_t at = rout.BeginRecord(Opcode::kChunkIndex);
    rout.U64(e.start_time);
    rout.U64(e.end_time);
    rout.U64(e.offset);
    rout.U64(e.length);
    const std::size_t mat = rout.Reserve32();
    for (const auto& [channel, offset] : e.message_index_offsets) {
      rout.U16(channel);
      rout.U64(offset);
    }
    rout.Patch32(mat);
    rout.U64(e.message_index_length);
    rout.Str(CompressionName(options_.compression));
    rout.U64(e.compressed_size);
    rout.U64(e.uncompressed_size);
    rout.EndRecord(at);
    chunk_index_records.push_back(std::move(r));
  }
  group(Opcode::kChunkIndex, chunk_index_records);
  group(Opcode::kMetadataIndex, metadata_index_records_);
  {
    std::vector<std::uint8_t> r;
    Out rout(r);
    const std::size_t at = rout.BeginRecord(Opcode::kStatistics);
    rout.U64(message_count_);
    rout.U16(static_cast<std::uint16_t>(schema_records_.size()));
    rout.U32(static_cast<std::uint32_t>(channel_records_.size()));
    rout.U32(0);  // attachments
    rout.U32(metadata_count_);
    rout.U32(static_cast<std::uint32_t>(chunk_indexes_.size()));
    rout.U64(first_time_);
    rout.U64(last_time_);
    const std::size_t mat = rout.Reserve32();
    for (const auto& [channel, count] : channel_counts_) {
      rout.U16(channel);
      rout.U64(count);
    }
    rout.Patch32(mat);
    rout.EndRecord(at);
    group(Opcode::kStatistics, {r});
  }
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const auto& [op, start, length] : groups) {
    const std::size_t at = out.BeginRecord(Opcode::kSummaryOffset);
    out.U8(static_cast<std::uint8_t>(op));
    out.U64(start);
    out.U64(length);
    out.EndRecord(at);
  }
  out.U8(static_cast<std::uint8_t>(Opcode::kFooter));
  out.U64(8 + 8 + 4);
  out.U64(summary_start);
  out.U64(summary_offset_start);
  // CRC from the summary start through summary_offset_start of the footer.
  out.U32(Crc32(summary.data(), summary.size()));
  out.Bytes(detail::kMagic, 8);
  WriteRaw(summary);
  if (::fsync(fd_) != 0 && errno != EINVAL) {
    throw McapError("mcap: cannot fsync " + path_ + ": " + std::strerror(errno));
  }
}

}  // namespace teleop::mcap

#include "bytes.hpp"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <set>

namespace teleop::mcap {

using detail::In;

namespace {

std::string At(const std::string& name, std::uint64_t offset) {
  return name + " at offset " + std::to_string(offset);
}

struct ChunkIndexRecord {
  std::uint64_t start_time, end_time, offset, length, message_index_length, compressed_size,
      uncompressed_size;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::string compression;
};

class Parser {
 public:
  Parser(const std::vector<std::uint8_t>& bytes, const std::string& name)
      : b_(bytes), name_(name) {}

  McapFile Run() {
    if (b_.size() < 8 || !std::equal(detail::kMagic, detail::kMagic + 8, b_.begin())) {
      throw McapError(name_ + ": not an MCAP file (expected the magic 89 4D 43 41 50 30 0D 0A)");
    }
    std::uint64_t pos = 8;
    bool header = false, data_end = false;
    std::uint64_t summary_start = 0;  // Just after DataEnd.
    while (pos < b_.size()) {
      // A record cut short at the end: what a killed writer leaves. Stop there.
      if (b_.size() - pos < 9) return Stop(pos, "a record header cut short");
      const auto op = static_cast<Opcode>(b_[pos]);
      In len(&b_[pos + 1], &b_[pos + 9], At(name_, pos));
      const std::uint64_t length = len.U64();
      if (length > b_.size() - pos - 9) {
        return Stop(pos, "a record of " + std::to_string(length) + " bytes cut short");
      }
      In body(&b_[pos + 9], &b_[pos + 9 + length], At(name_, pos));
      if (!header && op != Opcode::kHeader) {
        throw McapError(At(name_, pos) + ": expected the Header record first, found opcode " +
                        std::to_string(static_cast<int>(op)));
      }
      switch (op) {
        case Opcode::kHeader:
          file_.profile = body.Str();
          file_.library = body.Str();
          header = true;
          break;
        case Opcode::kSchema:
        case Opcode::kChannel:
        case Opcode::kMessage:
          if (!data_end)
            Record(op, body, pos, false);
          else
            SummaryRecord(op, body, pos);
          break;
        case Opcode::kChunk:
          if (data_end) throw McapError(At(name_, pos) + ": Chunk in the summary");
          Chunk(body, pos);
          break;
        case Opcode::kMessageIndex:
          MessageIndex(body, pos);
          break;
        case Opcode::kChunkIndex:
        case Opcode::kStatistics:
        case Opcode::kMetadataIndex:
        case Opcode::kAttachmentIndex:
          if (!data_end) throw McapError(At(name_, pos) + ": summary record in the data section");
          SummaryRecord(op, body, pos);
          break;
        case Opcode::kSummaryOffset:
          if (summary_offset_start_ == 0) summary_offset_start_ = pos;
          ++file_.summary_offsets;
          break;
        case Opcode::kMetadata: {
          std::string mname = body.Str();
          file_.metadata.emplace_back(mname, body.StrMap());
          break;
        }
        case Opcode::kAttachment:
          break;
        case Opcode::kDataEnd: {
          const std::uint32_t crc = body.U32();
          const std::uint32_t found = Crc32(b_.data(), pos);
          if (crc != 0 && crc != found) {
            throw McapError(At(name_, pos) + ": data section CRC expected " + Hex(crc) +
                            ", found " + Hex(found));
          }
          data_end = true;
          summary_start = pos + 9 + length;
          break;
        }
        case Opcode::kFooter: {
          const std::uint64_t s_start = body.U64();
          const std::uint64_t s_offset = body.U64();
          const std::uint32_t crc = body.U32();
          if (s_start != 0) {
            if (s_start != summary_start) {
              throw McapError(At(name_, pos) + ": footer summary_start expected " +
                              std::to_string(summary_start) + ", found " + std::to_string(s_start));
            }
            if (crc != 0) {
              const std::uint32_t found = Crc32(&b_[s_start], pos + 9 + 16 - s_start);
              if (crc != found) {
                throw McapError(At(name_, pos) + ": summary CRC expected " + Hex(crc) + ", found " +
                                Hex(found));
              }
            }
            if (s_offset != 0 && s_offset != summary_offset_start_) {
              throw McapError(At(name_, pos) + ": footer summary_offset_start expected " +
                              std::to_string(summary_offset_start_) + ", found " +
                              std::to_string(s_offset));
            }
          }
          const std::uint64_t end = pos + 9 + length;
          if (b_.size() - end < 8) return Stop(end, "the closing magic cut short");
          if (b_.size() - end != 8 || !std::equal(detail::kMagic, detail::kMagic + 8,
                                                  b_.begin() + static_cast<std::ptrdiff_t>(end))) {
            throw McapError(At(name_, end) + ": expected the closing magic after the footer");
          }
          file_.complete = true;
          CheckIndexes();
          return std::move(file_);
        }
        default:
          break;  // Unknown opcodes are skipped, as the specification asks.
      }
      pos += 9 + length;
    }
    return Stop(pos, "no footer");
  }

 private:
  static std::string Hex(std::uint32_t v) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%08x", v);
    return buf;
  }

  McapFile Stop(std::uint64_t pos, const std::string& why) {
    file_.complete = false;
    file_.stopped = At(name_, pos) + ": " + why + " (file ends at " + std::to_string(b_.size()) +
                    "); read up to the last complete record";
    return std::move(file_);
  }

  void Record(Opcode op, In& body, std::uint64_t pos, bool in_chunk) {
    if (op == Opcode::kSchema) {
      McapSchema s;
      s.id = body.U16();
      s.name = body.Str();
      s.encoding = body.Str();
      s.data = body.Str();
      if (s.id == 0) throw McapError(At(name_, pos) + ": schema id expected >= 1, found 0");
      file_.schemas[s.id] = std::move(s);
    } else if (op == Opcode::kChannel) {
      McapChannel c;
      c.id = body.U16();
      c.schema_id = body.U16();
      c.topic = body.Str();
      c.message_encoding = body.Str();
      c.metadata = body.StrMap();
      if (c.schema_id != 0 && file_.schemas.count(c.schema_id) == 0) {
        throw McapError(At(name_, pos) + ": channel " + c.topic + " uses schema " +
                        std::to_string(c.schema_id) + " before its Schema record");
      }
      file_.channels[c.id] = std::move(c);
    } else if (op == Opcode::kMessage) {
      McapMessage m;
      m.channel_id = body.U16();
      m.sequence = body.U32();
      m.log_time = body.U64();
      m.publish_time = body.U64();
      const std::uint64_t n = body.left();
      const std::uint8_t* p = body.Take(n);
      m.data.assign(p, p + n);
      if (file_.channels.count(m.channel_id) == 0) {
        throw McapError(At(name_, pos) + ": message on channel " + std::to_string(m.channel_id) +
                        " before its Channel record");
      }
      if (!in_chunk) ++loose_messages_;
      file_.messages.push_back(std::move(m));
    }
  }

  void SummaryRecord(Opcode op, In& body, std::uint64_t pos) {
    file_.has_summary = true;
    if (op == Opcode::kSchema) {
      const std::uint16_t id = body.U16();
      if (file_.schemas.count(id) == 0) {
        throw McapError(At(name_, pos) + ": summary schema " + std::to_string(id) +
                        " not in the data section");
      }
    } else if (op == Opcode::kChannel) {
      const std::uint16_t id = body.U16();
      if (file_.channels.count(id) == 0) {
        throw McapError(At(name_, pos) + ": summary channel " + std::to_string(id) +
                        " not in the data section");
      }
    } else if (op == Opcode::kChunkIndex) {
      ChunkIndexRecord r;
      r.start_time = body.U64();
      r.end_time = body.U64();
      r.offset = body.U64();
      r.length = body.U64();
      const std::uint32_t n = body.U32();
      In m = body.Sub(n);
      while (!m.empty()) {
        const std::uint16_t channel = m.U16();
        r.message_index_offsets[channel] = m.U64();
      }
      r.message_index_length = body.U64();
      r.compression = body.Str();
      r.compressed_size = body.U64();
      r.uncompressed_size = body.U64();
      chunk_index_records_.push_back(std::move(r));
      ++file_.chunk_indexes;
    } else if (op == Opcode::kStatistics) {
      McapStatistics& s = file_.statistics;
      s.message_count = body.U64();
      s.schema_count = body.U16();
      s.channel_count = body.U32();
      s.attachment_count = body.U32();
      s.metadata_count = body.U32();
      s.chunk_count = body.U32();
      s.message_start_time = body.U64();
      s.message_end_time = body.U64();
      const std::uint32_t n = body.U32();
      In m = body.Sub(n);
      while (!m.empty()) {
        const std::uint16_t channel = m.U16();
        s.channel_message_counts[channel] = m.U64();
      }
      have_statistics_ = true;
    }
  }

  void Chunk(In& body, std::uint64_t pos) {
    McapChunkInfo info;
    info.offset = pos;
    info.start_time = body.U64();
    info.end_time = body.U64();
    const std::uint64_t size = body.U64();
    const std::uint32_t crc = body.U32();
    info.compression = body.Str();
    const std::uint64_t length = body.U64();
    const std::uint8_t* data = body.Take(length);
    const std::vector<std::uint8_t> records =
        detail::Decompress(info.compression, data, length, size, At(name_, pos) + " chunk");
    if (crc != 0) {
      const std::uint32_t found = Crc32(records.data(), records.size());
      if (found != crc) {
        throw McapError(At(name_, pos) + ": chunk CRC expected " + Hex(crc) + ", found " +
                        Hex(found));
      }
    }
    const std::size_t first = file_.messages.size();
    std::uint64_t at = 0;
    while (at < records.size()) {
      In head(&records[at], records.data() + records.size(), At(name_, pos) + " chunk record");
      const auto op = static_cast<Opcode>(head.U8());
      const std::uint64_t n = head.U64();
      In inner = head.Sub(n);
      if (op == Opcode::kMessage) {
        chunk_message_offsets_[{pos, at}] = file_.messages.size();
      }
      if (op == Opcode::kSchema || op == Opcode::kChannel || op == Opcode::kMessage) {
        Record(op, inner, pos, true);
      }
      at += 9 + n;
    }
    for (std::size_t i = first; i < file_.messages.size(); ++i) {
      const std::uint64_t t = file_.messages[i].log_time;
      if (t < info.start_time || t > info.end_time) {
        throw McapError(At(name_, pos) + ": message log time " + std::to_string(t) +
                        " outside the chunk's [" + std::to_string(info.start_time) + ", " +
                        std::to_string(info.end_time) + "]");
      }
    }
    info.messages = file_.messages.size() - first;
    file_.chunks.push_back(info);
    last_chunk_ = pos;
  }

  void MessageIndex(In& body, std::uint64_t pos) {
    const std::uint16_t channel = body.U16();
    const std::uint32_t n = body.U32();
    In entries = body.Sub(n);
    ++file_.message_indexes;
    message_index_at_[pos] = channel;
    while (!entries.empty()) {
      const std::uint64_t time = entries.U64();
      const std::uint64_t offset = entries.U64();
      auto it = chunk_message_offsets_.find({last_chunk_, offset});
      if (it == chunk_message_offsets_.end()) {
        throw McapError(At(name_, pos) + ": message index of channel " + std::to_string(channel) +
                        " points at offset " + std::to_string(offset) +
                        " of the chunk, where no message starts");
      }
      const McapMessage& m = file_.messages[it->second];
      if (m.channel_id != channel || m.log_time != time) {
        throw McapError(At(name_, pos) + ": message index entry (channel " +
                        std::to_string(channel) + ", time " + std::to_string(time) +
                        ") does not match the message (channel " + std::to_string(m.channel_id) +
                        ", time " + std::to_string(m.log_time) + ")");
      }
      ++indexed_messages_;
    }
  }

  void CheckIndexes() {
    if (!file_.has_summary) return;
    if (chunk_index_records_.size() != file_.chunks.size()) {
      throw McapError(name_ + ": chunk indexes expected " + std::to_string(file_.chunks.size()) +
                      " (one per chunk), found " + std::to_string(chunk_index_records_.size()));
    }
    for (std::size_t i = 0; i < file_.chunks.size(); ++i) {
      const ChunkIndexRecord& r = chunk_index_records_[i];
      const McapChunkInfo& c = file_.chunks[i];
      if (r.offset != c.offset || r.start_time != c.start_time || r.end_time != c.end_time ||
          r.compression != c.compression) {
        throw McapError(name_ + ": chunk index " + std::to_string(i) + " (offset " +
                        std::to_string(r.offset) + ") does not match the chunk at offset " +
                        std::to_string(c.offset));
      }
      for (const auto& [channel, offset] : r.message_index_offsets) {
        auto it = message_index_at_.find(offset);
        if (it == message_index_at_.end() || it->second != channel) {
          throw McapError(name_ + ": chunk index " + std::to_string(i) +
                          " names a message index of channel " + std::to_string(channel) +
                          " at offset " + std::to_string(offset) + " that is not there");
        }
      }
    }
    if (indexed_messages_ != file_.messages.size() - loose_messages_) {
      throw McapError(name_ + ": message indexes cover " + std::to_string(indexed_messages_) +
                      " messages, expected " +
                      std::to_string(file_.messages.size() - loose_messages_));
    }
    if (have_statistics_) {
      const McapStatistics& s = file_.statistics;
      if (s.message_count != file_.messages.size() || s.chunk_count != file_.chunks.size() ||
          s.channel_count != file_.channels.size() || s.schema_count != file_.schemas.size()) {
        throw McapError(name_ + ": statistics (" + std::to_string(s.message_count) + " messages, " +
                        std::to_string(s.chunk_count) + " chunks) do not match the file (" +
                        std::to_string(file_.messages.size()) + " messages, " +
                        std::to_string(file_.chunks.size()) + " chunks)");
      }
      std::map<std::uint16_t, std::uint64_t> counts;
      for (const auto& [id, c] : file_.channels) counts[id] = 0;
      for (const McapMessage& m : file_.messages) ++counts[m.channel_id];
      if (counts != s.channel_message_counts) {
        throw McapError(name_ + ": statistics' channel message counts do not match the messages");
      }
    }
  }

  const std::vector<std::uint8_t>& b_;
  std::string name_;
  McapFile file_;
  std::uint64_t summary_offset_start_ = 0, last_chunk_ = 0;
  std::map<std::pair<std::uint64_t, std::uint64_t>, std::size_t> chunk_message_offsets_;
  std::map<std::uint64_t, std::uint16_t> message_index_at_;
  std::vector<ChunkIndexRecord> chunk_index_records_;
  std::size_t indexed_messages_ = 0, loose_messages_ = 0;
  bool have_statistics_ = false;
};

}  // namespace

McapFile ParseMcap(const std::vector<std::uint8_t>& bytes, const std::string& name) {
  return Parser(bytes, name).Run();
}

McapFile ReadMcap(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw McapError("mcap: cannot open " + path);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  return ParseMcap(bytes, path);
}

}  // namespace teleop::mcap

// The MCAP writer and reader (docs/recording.md): round trip, chunking, compression, CRCs, the
// indexes and summary, and what a killed writer leaves.
#include <teleop/mcap/mcap.hpp>

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace teleop::mcap {
namespace {

std::string TempPath(const std::string& name) {
  return "/tmp/teleop_mcap_test_" + std::to_string(getpid()) + "_" + name;
}

std::vector<std::uint8_t> Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
}

/// Payload of message i on channel c: 4-byte CDR header, then recognisable bytes.
std::vector<std::uint8_t> Payload(int c, int i) {
  std::vector<std::uint8_t> p{0x00, 0x01, 0x00, 0x00};
  for (int k = 0; k < 40 + (i % 7); ++k) p.push_back(static_cast<std::uint8_t>(c * 31 + i + k));
  return p;
}

struct Written {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time, publish_time;
  std::vector<std::uint8_t> data;
};

/// Two channels, `n` messages alternating, log times 1 ms apart from 1.7e18 ns.
std::vector<Written> WriteFile(const std::string& path, McapWriterOptions options, int n) {
  McapWriter writer(path, options);
  const std::uint16_t s1 = writer.AddSchema("teleop_msgs/msg/A", "ros2msg", "float64 x\n");
  const std::uint16_t s2 = writer.AddSchema("teleop_msgs/msg/B", "ros2msg", "uint32 y\n");
  const std::uint16_t c0 =
      writer.AddChannel(s1, "rt/teleop/a", "cdr", {{"offered_qos_profiles", ""}});
  const std::uint16_t c1 = writer.AddChannel(s2, "rt/teleop/b", "cdr", {});
  writer.AddMetadata("teleop", {{"k", "v"}});
  std::vector<Written> out;
  for (int i = 0; i < n; ++i) {
    const std::uint16_t c = i % 2 ? c1 : c0;
    Written w{c, static_cast<std::uint32_t>(i), 1'700'000'000'000'000'000ull + 1'000'000ull * i,
              12345ull + i, Payload(c, i)};
    writer.Write(w.channel, w.sequence, w.log_time, w.publish_time, w.data.data(), w.data.size());
    out.push_back(std::move(w));
  }
  writer.Close();
  return out;
}

void ExpectSame(const std::vector<Written>& written, const McapFile& file) {
  ASSERT_EQ(file.messages.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) {
    const McapMessage& m = file.messages[i];
    EXPECT_EQ(m.channel_id, written[i].channel) << i;
    EXPECT_EQ(m.sequence, written[i].sequence) << i;
    EXPECT_EQ(m.log_time, written[i].log_time) << i;
    EXPECT_EQ(m.publish_time, written[i].publish_time) << i;
    EXPECT_EQ(m.data, written[i].data) << i;
  }
}

TEST(Mcap, RoundTripWithChunksIndexesAndSummary) {
  const std::string path = TempPath("round_trip.mcap");
  McapWriterOptions options;
  options.compression = Compression::kNone;
  options.chunk_bytes = 4096;  // About 60 messages a chunk.
  const auto written = WriteFile(path, options, 1000);
  const McapFile file = ReadMcap(path);
  EXPECT_TRUE(file.complete) << file.stopped;
  EXPECT_EQ(file.profile, "ros2");
  ExpectSame(written, file);
  ASSERT_EQ(file.schemas.size(), 2u);
  EXPECT_EQ(file.schemas.at(1).name, "teleop_msgs/msg/A");
  EXPECT_EQ(file.schemas.at(2).data, "uint32 y\n");
  ASSERT_EQ(file.channels.size(), 2u);
  EXPECT_EQ(file.channels.at(0).topic, "rt/teleop/a");
  EXPECT_EQ(file.channels.at(0).schema_id, 1);
  EXPECT_EQ(file.channels.at(0).message_encoding, "cdr");
  EXPECT_EQ(file.channels.at(0).metadata.count("offered_qos_profiles"), 1u);
  ASSERT_EQ(file.metadata.size(), 1u);
  EXPECT_EQ(file.metadata[0].second.at("k"), "v");
  // 1000 messages of ~70 bytes in 4 KiB chunks: 16 to 18 chunks, each indexed.
  EXPECT_GE(file.chunks.size(), 15u);
  EXPECT_LE(file.chunks.size(), 20u);
  EXPECT_TRUE(file.has_summary);
  EXPECT_EQ(file.chunk_indexes, file.chunks.size());
  EXPECT_EQ(file.message_indexes, 2 * file.chunks.size());
  EXPECT_EQ(file.statistics.message_count, 1000u);
  EXPECT_EQ(file.statistics.channel_message_counts.at(0), 500u);
  EXPECT_EQ(file.statistics.message_start_time, written.front().log_time);
  EXPECT_EQ(file.statistics.message_end_time, written.back().log_time);
  EXPECT_EQ(file.statistics.metadata_count, 1u);
  // Schema, Channel, ChunkIndex, MetadataIndex, Statistics groups.
  EXPECT_EQ(file.summary_offsets, 5u);
}

class Compressed : public ::testing::TestWithParam<Compression> {};

TEST_P(Compressed, RoundTripsAndShrinks) {
  const std::string path = TempPath(std::string("compressed_") + CompressionName(GetParam()));
  McapWriterOptions options;
  options.compression = GetParam();
  options.chunk_bytes = 64 * 1024;
  const auto written = WriteFile(path, options, 5000);
  const McapFile file = ReadMcap(path);
  EXPECT_TRUE(file.complete);
  ExpectSame(written, file);
  for (const McapChunkInfo& c : file.chunks) EXPECT_EQ(c.compression, CompressionName(GetParam()));
  // The same messages uncompressed take more room.
  const std::string plain = TempPath("plain.mcap");
  options.compression = Compression::kNone;
  WriteFile(plain, options, 5000);
  EXPECT_LT(Slurp(path).size(), Slurp(plain).size() * 3 / 4);
}

INSTANTIATE_TEST_SUITE_P(Mcap, Compressed,
                         ::testing::Values(Compression::kZstd, Compression::kLz4));

TEST(Mcap, AFlippedByteInAChunkFailsItsCrc) {
  const std::string path = TempPath("flip.mcap");
  McapWriterOptions options;
  options.compression = Compression::kNone;
  options.chunk_bytes = 4096;
  const auto written = WriteFile(path, options, 300);
  std::vector<std::uint8_t> bytes = Slurp(path);
  ASSERT_NO_THROW(ParseMcap(bytes, path));
  // Message 150's payload, found by its bytes.
  const std::vector<std::uint8_t>& needle = written[150].data;
  auto at = std::search(bytes.begin(), bytes.end(), needle.begin(), needle.end());
  ASSERT_NE(at, bytes.end());
  at[10] ^= 0x01;
  try {
    ParseMcap(bytes, path);
    FAIL() << "a flipped byte was not noticed";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("chunk CRC expected"), std::string::npos) << e.what();
  }
}

TEST(Mcap, AFlippedByteInTheSummaryFailsItsCrc) {
  const std::string path = TempPath("flip_summary.mcap");
  McapWriterOptions options;
  WriteFile(path, options, 100);
  std::vector<std::uint8_t> bytes = Slurp(path);
  // The statistics' message count (u64 100) sits in the summary, before the footer.
  const std::size_t footer = bytes.size() - 8 - 29;
  ASSERT_EQ(bytes[footer], 0x02);
  const std::uint8_t hundred[8] = {100, 0, 0, 0, 0, 0, 0, 0};
  auto at = std::find_end(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(footer),
                          hundred, hundred + 8);
  ASSERT_NE(at, bytes.begin() + static_cast<std::ptrdiff_t>(footer));
  *at = 101;
  EXPECT_THROW(
      {
        try {
          ParseMcap(bytes, path);
        } catch (const McapError& e) {
          EXPECT_NE(std::string(e.what()).find("summary CRC expected"), std::string::npos)
              << e.what();
          throw;
        }
      },
      McapError);
}

TEST(Mcap, ATruncatedFileReadsUpToItsLastCompleteChunk) {
  const std::string path = TempPath("truncated.mcap");
  McapWriterOptions options;
  options.compression = Compression::kZstd;
  options.chunk_bytes = 1024;  // About 15 messages a chunk, 10 chunks.
  const auto written = WriteFile(path, options, 150);
  const std::vector<std::uint8_t> bytes = Slurp(path);
  const McapFile full = ParseMcap(bytes, path);
  ASSERT_TRUE(full.complete);
  // Cut at every byte: never an exception, always a prefix of the messages, complete chunks only.
  std::size_t previous = 0;
  for (std::size_t cut = 8; cut < bytes.size(); ++cut) {
    const std::vector<std::uint8_t> head(bytes.begin(),
                                         bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    McapFile file;
    ASSERT_NO_THROW(file = ParseMcap(head, "cut")) << "cut at " << cut;
    ASSERT_FALSE(file.complete) << cut;
    ASSERT_LE(file.messages.size(), written.size());
    ASSERT_GE(file.messages.size(), previous) << cut;
    previous = file.messages.size();
    std::size_t in_chunks = 0;
    for (const McapChunkInfo& c : file.chunks) {
      in_chunks += c.messages;
      ASSERT_LT(c.offset, cut);
    }
    ASSERT_EQ(in_chunks, file.messages.size());
    for (std::size_t i = 0; i < file.messages.size(); ++i) {
      ASSERT_EQ(file.messages[i].data, written[i].data) << cut << " " << i;
    }
  }
  EXPECT_EQ(previous, written.size());
}

TEST(Mcap, ASigkilledWriterLeavesAReadableFile) {
  const std::string path = TempPath("killed.mcap");
  int pipe_fd[2];
  ASSERT_EQ(pipe(pipe_fd), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(pipe_fd[0]);
    McapWriterOptions options;
    options.chunk_bytes = 1u << 30;  // Chunks closed by hand below.
    McapWriter writer(path, options);
    const std::uint16_t s = writer.AddSchema("teleop_msgs/msg/A", "ros2msg", "float64 x\n");
    const std::uint16_t c = writer.AddChannel(s, "rt/teleop/a", "cdr", {});
    for (std::uint32_t i = 0;; ++i) {
      const auto p = Payload(0, static_cast<int>(i));
      writer.Write(c, i, 1000 + i, i, p.data(), p.size());
      if (i % 100 == 99) {
        writer.FlushChunk();
        const char done = 'c';
        if (write(pipe_fd[1], &done, 1) != 1) _exit(3);
      }
    }
  }
  close(pipe_fd[1]);
  char byte;
  for (int chunks = 0; chunks < 5; ++chunks) ASSERT_EQ(read(pipe_fd[0], &byte, 1), 1);
  // Five chunks written; the child is somewhere in the sixth (or later).
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  close(pipe_fd[0]);
  ASSERT_TRUE(WIFSIGNALED(status));
  const McapFile file = ReadMcap(path);
  EXPECT_FALSE(file.complete);
  EXPECT_GE(file.chunks.size(), 5u);
  ASSERT_EQ(file.messages.size(), 100 * file.chunks.size());
  for (std::size_t i = 0; i < file.messages.size(); ++i) {
    ASSERT_EQ(file.messages[i].sequence, i);
    ASSERT_EQ(file.messages[i].data, Payload(0, static_cast<int>(i)));
  }
}

TEST(Mcap, PollWritesAChunkThatIsOpenTooLong) {
  const std::string path = TempPath("poll.mcap");
  McapWriterOptions options;
  options.chunk_duration_ns = 20'000'000;  // 20 ms.
  McapWriter writer(path, options);
  const std::uint16_t c = writer.AddChannel(0, "/a", "cdr", {});
  const std::uint8_t p[4] = {0, 1, 0, 0};
  writer.Write(c, 1, 1, 1, p, 4);
  writer.Poll();
  EXPECT_EQ(writer.chunks_written(), 0u);
  usleep(30000);
  writer.Poll();
  EXPECT_EQ(writer.chunks_written(), 1u);
  // On disk already, before Close.
  EXPECT_EQ(ReadMcap(path).messages.size(), 1u);
}

TEST(Mcap, RefusesWhatIsNotMcap) {
  const std::vector<std::uint8_t> junk{'h', 'e', 'l', 'l', 'o', 0, 0, 0, 0, 0};
  EXPECT_THROW(ParseMcap(junk, "junk"), McapError);
  EXPECT_THROW(ReadMcap("/nonexistent/file.mcap"), McapError);
  EXPECT_THROW(McapWriter("/nonexistent/dir/file.mcap", McapWriterOptions{}), McapError);
  EXPECT_THROW(ParseCompression("gzip", "--compression"), McapError);
  EXPECT_EQ(ParseCompression("lz4", "--compression"), Compression::kLz4);
}

}  // namespace
}  // namespace teleop::mcap

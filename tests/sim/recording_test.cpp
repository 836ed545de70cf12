#include <teleop/recording/recording.hpp>

#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdio>
#include <fstream>
#include <string>

namespace teleop::recording {
namespace {

std::string TempPath(const std::string& name) {
  return "/tmp/teleop_recording_test_" + std::to_string(::getpid()) + "_" + name;
}

bool Exists(const std::string& path) { return std::ifstream(path).good(); }

const char* kHeader =
    "# teleop-recording 1\n# rate_hz: 100\n# units: time=s position=m\n# date: "
    "2024-01-01T00:00:00Z\n"
    "# source: test\nt,x,y,z\n";

std::string ErrorOf(const std::string& text) {
  try {
    ParseRecording(text, "demo.rec");
  } catch (const RecordingError& e) {
    return e.what();
  }
  return "";
}

TEST(Recording, RoundTripKeepsSamplesAndMetadata) {
  const std::string path = TempPath("roundtrip.rec");
  Recording r;
  r.metadata.rate_hz = 100;
  r.metadata.source = "unit test";
  r.metadata.extra["operator"] = "expert";
  for (int i = 0; i < 50; ++i)
    r.samples.push_back({0.01 * i, core::Vec3(0.001 * i, -0.5, 1e-6 * i)});
  WriteRecording(path, r);
  EXPECT_FALSE(Exists(path + ".partial"));
  const Recording back = ReadRecording(path);
  ASSERT_EQ(back.samples.size(), 50u);
  EXPECT_NEAR(back.samples[49].time, 0.49, 1e-9);
  EXPECT_NEAR(back.samples[49].position.x(), 0.049, 1e-9);
  EXPECT_EQ(back.metadata.source, "unit test");
  EXPECT_EQ(back.metadata.extra.at("operator"), "expert");
  EXPECT_EQ(back.metadata.rate_hz, 100);
  EXPECT_FALSE(back.metadata.date.empty());
  std::remove(path.c_str());
}

TEST(Recording, WriterFlushesPeriodicallyAndRenamesOnlyWhenFinalised) {
  const std::string path = TempPath("atomic.rec");
  {
    RecordingWriter writer(path, {}, 0.1);
    for (int i = 0; i <= 30; ++i) writer.Append({0.01 * i, core::Vec3(0.01 * i, 0, 0)});
    EXPECT_FALSE(Exists(path));
    // Flushed up to t >= 0.2 s already: a crash now keeps those samples in FILE.partial.
    std::ifstream partial(path + ".partial");
    std::string text((std::istreambuf_iterator<char>(partial)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("\n0.200000000,"), std::string::npos);
    writer.Finalise();
  }
  EXPECT_TRUE(Exists(path));
  EXPECT_FALSE(Exists(path + ".partial"));
  EXPECT_EQ(ReadRecording(path).samples.size(), 31u);
  std::remove(path.c_str());
}

TEST(Recording, AbandonedWriterLeavesThePartialFileOnly) {
  const std::string path = TempPath("abandoned.rec");
  {
    RecordingWriter writer(path, {}, 0.0);
    writer.Append({0.0, core::Vec3::Zero()});
  }
  EXPECT_FALSE(Exists(path));
  EXPECT_TRUE(Exists(path + ".partial"));
  std::remove((path + ".partial").c_str());
}

TEST(Recording, WriterRefusesBadSamples) {
  const std::string path = TempPath("bad.rec");
  RecordingWriter writer(path, {}, 0.1);
  writer.Append({0.0, core::Vec3::Zero()});
  EXPECT_THROW(writer.Append({0.0, core::Vec3::Zero()}), RecordingError);
  EXPECT_THROW(writer.Append({0.1, core::Vec3(NAN, 0, 0)}), RecordingError);
  EXPECT_THROW(writer.Finalise(), RecordingError);  // One sample only.
  std::remove((path + ".partial").c_str());
}

TEST(Recording, RefusesEmptyFile) {
  EXPECT_NE(ErrorOf("").find("demo.rec:1: expected the header line"), std::string::npos)
      << ErrorOf("");
}

TEST(Recording, RefusesWrongHeader) {
  const std::string e = ErrorOf("t,x,y,z\n0,0,0,0\n0.01,0,0,0\n");
  EXPECT_NE(e.find("demo.rec:1: expected the header line '# teleop-recording 1', found 't,x,y,z'"),
            std::string::npos)
      << e;
  const std::string units = ErrorOf(
      "# teleop-recording 1\n# rate_hz: 100\n# units: time=s position=mm\nt,x,y,z\n0,0,0,0\n");
  EXPECT_NE(
      units.find("demo.rec:3: units: expected 'time=s position=m', found 'time=s position=mm'"),
      std::string::npos)
      << units;
  const std::string no_rate =
      ErrorOf("# teleop-recording 1\n# units: time=s position=m\nt,x,y,z\n0,0,0,0\n");
  EXPECT_NE(no_rate.find("rate_hz"), std::string::npos) << no_rate;
}

TEST(Recording, RefusesOneSample) {
  const std::string e = ErrorOf(std::string(kHeader) + "0,0,0,0\n");
  EXPECT_NE(e.find("expected at least 2 samples, found 1"), std::string::npos) << e;
}

TEST(Recording, RefusesNaNNamingLineAndField) {
  const std::string e = ErrorOf(std::string(kHeader) + "0,0,0,0\n0.01,0,nan,0\n");
  EXPECT_NE(e.find("demo.rec:8: field y: expected a finite number (m), found 'nan'"),
            std::string::npos)
      << e;
}

TEST(Recording, RefusesNonMonotonicTime) {
  const std::string e = ErrorOf(std::string(kHeader) + "0,0,0,0\n0.02,0,0,0\n0.01,0,0,0\n");
  EXPECT_NE(e.find("demo.rec:9: field t: expected > 0.02 s (the previous sample), found 0.01"),
            std::string::npos)
      << e;
}

TEST(Recording, RefusesWrongFieldCount) {
  const std::string e = ErrorOf(std::string(kHeader) + "0,0,0\n");
  EXPECT_NE(e.find("demo.rec:7: expected 4 fields t,x,y,z, found 3"), std::string::npos) << e;
}

}  // namespace
}  // namespace teleop::recording

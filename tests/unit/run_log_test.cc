// The run log (common/log/run_log.h): what RunLogWriter writes, read_run_log reads back,
// every sample in order with the header; a tail cut inside a record is reported and every
// record before it stays readable; a damaged record is named by index and byte offset, never
// read as data; a file that is not a run log throws; an unchecked aero-log-1 file still reads.
#include "aero/log/run_log.h"

#include <google/protobuf/util/delimited_message_util.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace aero::log {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed at the end.
class RunLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::path(::testing::TempDir()) / "run_log_test.XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr) << tmpl;
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

RunHeader header() {
  RunHeader h;
  h.set_scenario("step");
  h.set_plant("sim");
  h.set_mode("lockstep");
  h.set_period_s(0.002);
  h.set_duration_s(4.0);
  h.add_controllers("cascade");
  h.add_controllers("lqr");
  return h;
}

Sample sample(std::uint64_t i) {
  static const char* const kTopics[] = {"aero/sensors", "aero/state", "aero/command",
                                        "aero/applied"};
  Sample s;
  s.set_topic(kTopics[i % 4]);
  s.set_writer(i % 4 == 2 ? (i % 8 == 2 ? "cascade" : "lqr") : "01.0f.aa.bb");
  s.set_k(i / 4);
  s.set_t_ns(static_cast<std::int64_t>(i / 4) * 2'000'000);
  s.set_receive_wall_ns(1'700'000'000'000'000'000 + static_cast<std::int64_t>(i));
  std::string cdr(8 + i % 13, '\0');
  for (std::size_t b = 0; b < cdr.size(); ++b) cdr[b] = static_cast<char>((i * 31 + b) & 0xff);
  s.set_cdr(cdr);
  return s;
}

std::vector<Sample> read_all(const std::string& p, ReadResult* result) {
  std::vector<Sample> out;
  *result = read_run_log(p, [&](const Sample& s) { out.push_back(s); });
  return out;
}

void expect_same(const Sample& a, const Sample& b, std::size_t i) {
  EXPECT_EQ(a.topic(), b.topic()) << "sample " << i;
  EXPECT_EQ(a.writer(), b.writer()) << "sample " << i;
  EXPECT_EQ(a.k(), b.k()) << "sample " << i;
  EXPECT_EQ(a.t_ns(), b.t_ns()) << "sample " << i;
  EXPECT_EQ(a.receive_wall_ns(), b.receive_wall_ns()) << "sample " << i;
  EXPECT_EQ(a.cdr(), b.cdr()) << "sample " << i;
}

void write_log(const std::string& p, std::uint64_t n) {
  RunLogWriter w(p, header());
  for (std::uint64_t i = 0; i < n; ++i) w.write(sample(i));
  EXPECT_EQ(w.records(), n);
}

TEST_F(RunLogTest, WrittenLogReadsBackEverySampleInOrderWithTheHeader) {
  constexpr std::uint64_t kN = 1000;  // past several flushes
  const std::string p = path("run.log");
  write_log(p, kN);
  ReadResult r;
  const std::vector<Sample> got = read_all(p, &r);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.samples, kN);
  ASSERT_EQ(got.size(), kN);
  for (std::uint64_t i = 0; i < kN; ++i) expect_same(got[i], sample(i), i);
  EXPECT_EQ(r.header.scenario(), "step");
  EXPECT_EQ(r.header.plant(), "sim");
  EXPECT_EQ(r.header.mode(), "lockstep");
  EXPECT_EQ(r.header.period_s(), 0.002);
  EXPECT_EQ(r.header.duration_s(), 4.0);
  ASSERT_EQ(r.header.controllers_size(), 2);
  EXPECT_EQ(r.header.controllers(0), "cascade");
  EXPECT_EQ(r.header.controllers(1), "lqr");
  EXPECT_EQ(r.header.format(), "aero-log-2");
  EXPECT_TRUE(r.checksummed);
  EXPECT_EQ(r.problem(), "");
}

TEST_F(RunLogTest, LogWithOnlyTheHeaderHasNoSamples) {
  const std::string p = path("empty.log");
  write_log(p, 0);
  ReadResult r;
  EXPECT_TRUE(read_all(p, &r).empty());
  EXPECT_EQ(r.samples, 0u);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.header.scenario(), "step");
}

TEST_F(RunLogTest, FlushedRecordsAreReadableWhileTheWriterIsOpen) {
  const std::string p = path("open.log");
  RunLogWriter w(p, header());
  for (std::uint64_t i = 0; i < 10; ++i) w.write(sample(i));
  w.flush();
  ReadResult r;
  const std::vector<Sample> got = read_all(p, &r);
  EXPECT_EQ(got.size(), 10u);
  EXPECT_FALSE(r.truncated);
}

TEST_F(RunLogTest, FileCutInTheLastRecordReadsEveryEarlierRecordAndSaysTruncated) {
  constexpr std::uint64_t kN = 300;
  const std::string p = path("cut.log");
  write_log(p, kN - 1);
  const auto before_last = fs::file_size(p);
  write_log(p, kN);
  const auto whole = fs::file_size(p);
  ASSERT_GT(whole, before_last + 2);

  // Cut at every byte inside the last record: its length, any field, one byte short.
  for (auto size = before_last + 1; size < whole; ++size) {
    const std::string cut = path("cut_" + std::to_string(size) + ".log");
    fs::copy_file(p, cut);
    fs::resize_file(cut, size);
    ReadResult r;
    const std::vector<Sample> got = read_all(cut, &r);
    EXPECT_TRUE(r.truncated) << "cut at " << size << " of " << whole;
    EXPECT_FALSE(r.damaged) << "cut at " << size;
    EXPECT_EQ(r.bad_record, kN) << "cut at " << size;
    EXPECT_EQ(r.bad_offset_bytes, before_last) << "cut at " << size;
    EXPECT_EQ(r.samples, kN - 1) << "cut at " << size;
    ASSERT_EQ(got.size(), kN - 1) << "cut at " << size;
    for (std::uint64_t i = 0; i < kN - 1; ++i) expect_same(got[i], sample(i), i);
    EXPECT_EQ(r.header.scenario(), "step");
  }
}

// The byte offsets of every frame, read from the file as the format defines it: the magic, then
// varint length, record, CRC-32.
std::vector<std::uint64_t> frame_offsets(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::uint64_t> out;
  std::uint64_t at = sizeof(kMagic) - 1;
  while (at < bytes.size()) {
    out.push_back(at);
    std::uint64_t length = 0;
    for (int shift = 0;; shift += 7) {
      const auto c = static_cast<unsigned char>(bytes[at++]);
      length |= std::uint64_t{c & 0x7fu} << shift;
      if ((c & 0x80) == 0) break;
    }
    at += length + 4;
  }
  return out;
}

TEST_F(RunLogTest, FlippedByteInARecordNamesThatRecordAndItsOffsetAndReadsNothingFromIt) {
  constexpr std::uint64_t kN = 50;
  const std::string p = path("whole.log");
  write_log(p, kN);
  const auto frames = frame_offsets(p);
  ASSERT_EQ(frames.size(), kN + 1);  // the header and every sample
  const auto size = fs::file_size(p);
  // Damage record 20's payload (past its length byte), then its checksum's last byte.
  for (const std::uint64_t delta : {std::uint64_t{3}, frames[21] - frames[20] - 1}) {
    const std::string bad = path("bad_" + std::to_string(delta) + ".log");
    fs::copy_file(p, bad, fs::copy_options::overwrite_existing);
    {
      std::fstream f(bad, std::ios::binary | std::ios::in | std::ios::out);
      f.seekg(static_cast<std::streamoff>(frames[20] + delta));
      const char c = static_cast<char>(f.get());
      f.seekp(static_cast<std::streamoff>(frames[20] + delta));
      f.put(static_cast<char>(c ^ 0x10));
    }
    ReadResult r;
    const std::vector<Sample> got = read_all(bad, &r);
    EXPECT_TRUE(r.damaged) << "byte " << delta << " of record 20";
    EXPECT_FALSE(r.truncated);
    EXPECT_EQ(r.bad_record, 20u);
    EXPECT_EQ(r.bad_offset_bytes, frames[20]);
    EXPECT_EQ(r.unread_bytes, size - frames[20]);
    ASSERT_EQ(got.size(), 19u);  // samples 0..18 are records 1..19
    for (std::uint64_t i = 0; i < got.size(); ++i) expect_same(got[i], sample(i), i);
    EXPECT_NE(r.problem().find("record 20 at byte " + std::to_string(frames[20])),
              std::string::npos)
        << r.problem();
  }
}

TEST_F(RunLogTest, DamagedHeaderThrowsNamingTheFile) {
  const std::string p = path("header.log");
  write_log(p, 3);
  {
    std::fstream f(p, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(static_cast<std::streamoff>(sizeof(kMagic) - 1 + 4));
    f.put('\x7f');
  }
  try {
    read_run_log(p, [](const Sample&) {});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("header"), std::string::npos) << e.what();
  }
}

TEST_F(RunLogTest, UncheckedFormatOneLogStillReadsAndSaysItHasNoChecksums) {
  const std::string p = path("v1.log");
  {
    std::ofstream out(p, std::ios::binary);
    LogRecord record;
    *record.mutable_header() = header();
    record.mutable_header()->set_format("aero-log-1");
    ASSERT_TRUE(google::protobuf::util::SerializeDelimitedToOstream(record, &out));
    for (std::uint64_t i = 0; i < 7; ++i) {
      record.Clear();
      *record.mutable_sample() = sample(i);
      ASSERT_TRUE(google::protobuf::util::SerializeDelimitedToOstream(record, &out));
    }
  }
  ReadResult r;
  const std::vector<Sample> got = read_all(p, &r);
  EXPECT_FALSE(r.checksummed);
  EXPECT_EQ(r.header.format(), "aero-log-1");
  ASSERT_EQ(got.size(), 7u);
  for (std::uint64_t i = 0; i < got.size(); ++i) expect_same(got[i], sample(i), i);
}

TEST_F(RunLogTest, FileCutAtARecordBoundaryIsNotTruncated) {
  const std::string p = path("boundary.log");
  write_log(p, 5);
  const auto size = fs::file_size(p);
  write_log(p, 6);
  fs::resize_file(p, size);
  ReadResult r;
  EXPECT_EQ(read_all(p, &r).size(), 5u);
  EXPECT_FALSE(r.truncated);
}

TEST_F(RunLogTest, FileThatIsNotALogThrows) {
  const std::string text = path("notes.txt");
  {
    std::ofstream out(text);
    out << "this is not a run log, only some words in a text file\n";
  }
  EXPECT_THROW(read_run_log(text, [](const Sample&) {}), std::runtime_error);

  const std::string empty = path("empty");
  { std::ofstream out(empty); }
  EXPECT_THROW(read_run_log(empty, [](const Sample&) {}), std::runtime_error);

  // A well-formed record stream whose first record is a sample, not a header.
  const std::string headless = path("headless.log");
  {
    std::ofstream out(headless, std::ios::binary);
    LogRecord record;
    *record.mutable_sample() = sample(0);
    ASSERT_TRUE(google::protobuf::util::SerializeDelimitedToOstream(record, &out));
  }
  std::uint64_t called = 0;
  EXPECT_THROW(read_run_log(headless, [&](const Sample&) { ++called; }), std::runtime_error);
  EXPECT_EQ(called, 0u);
}

TEST_F(RunLogTest, MissingFileThrowsNamingIt) {
  const std::string p = path("absent.log");
  try {
    read_run_log(p, [](const Sample&) {});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST_F(RunLogTest, WriterThatCannotCreateTheFileThrowsNamingThePath) {
  const std::string p = path("no/such/dir/run.log");
  try {
    RunLogWriter w(p, header());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aero::log

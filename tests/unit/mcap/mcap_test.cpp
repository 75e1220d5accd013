// The MCAP writer and reader (common/mcap): round trips with and without zstd, chunk closing
// by size and by period, files cut at every record boundary and inside records, the summary
// section's consistency with the data (checked by an independent record walker), and write
// failures (unwritable path, disk full, a killed writer).

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <cstring>
#include <thread>

#include <gtest/gtest.h>

#include "common/mcap/format.h"
#include "common/mcap/mcap.h"
#include "common/mcap/schemas.h"
#include "tests/unit/mcap/mcap_test_util.h"

namespace skyarm::mcap {
namespace {

using test::RawRecord;
using test::TempDir;

std::string payload(std::size_t i) {
  // CDR-looking bytes of varying length (0..~200), deterministic.
  std::string s = std::string("\x00\x01\x00\x00", 4);
  for (std::size_t k = 0; k < (i * 37) % 200; ++k) s.push_back(static_cast<char>((i * 31 + k * 7) & 0xFF));
  return s;
}

/// A forked child's report (the text it sent back) and waitpid status.
struct ChildResult {
  std::string report;
  int status = 0;
};

/// Runs `child(fd)` in a forked process, so that what it does to itself (a file-size limit,
/// SIGKILL) stays there; it writes its report to `fd` (send()). The child exits 0 when `child`
/// returns. status -1: no pipe or no fork.
ChildResult run_in_child(const std::function<void(int fd)>& child) {
  int fds[2];
  if (::pipe(fds) != 0) return {"pipe failed", -1};
  const pid_t pid = ::fork();
  if (pid < 0) return {"fork failed", -1};
  if (pid == 0) {
    ::close(fds[0]);
    child(fds[1]);
    ::_exit(0);
  }
  ::close(fds[1]);
  ChildResult r;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) r.report.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  ::waitpid(pid, &r.status, 0);
  return r;
}

void send(int fd, const std::string& text) { (void)!::write(fd, text.data(), text.size()); }

struct Written {
  std::vector<Message> messages;
  std::uint16_t ch1 = 0, ch2 = 0;
};

Written write_sample(const std::string& path, const WriterOptions& opt, std::size_t n = 500,
                     bool extras = true) {
  Written w;
  Writer writer(path, opt);
  const auto& st = schema_for("skyarm::msg::PlantState");
  auto s1 = writer.add_schema(st.name, st.encoding, st.data);
  auto s2 = writer.add_schema("skyarm/msg/ControlCommand", "ros2msg", schema_for("ControlCommand").data);
  w.ch1 = writer.add_channel(s1, "skyarm/plant/state", "cdr", {{"qos_profile", "periodic_reader"}});
  w.ch2 = writer.add_channel(s2, "skyarm/controller/command", "cdr");
  if (extras) {
    writer.add_metadata("skyarm.run", {{"scenario", "paper.yaml"}, {"latency_ms", "0"}});
    writer.add_attachment("scenario.yaml", "application/yaml", "duration: 10\n", 5, 6);
  }
  for (std::size_t i = 0; i < n; ++i) {
    Message m;
    m.channel_id = (i % 3 == 0) ? w.ch2 : w.ch1;
    m.sequence = static_cast<std::uint32_t>(i);
    m.log_time = 1'700'000'000'000'000'000ull + i * 1'000'000ull;
    m.publish_time = m.log_time - 1000;
    m.data = payload(i);
    writer.write(m);
    w.messages.push_back(m);
  }
  writer.close();
  return w;
}

std::vector<Message> read_messages(const std::string& path, FileSummary* summary = nullptr) {
  Reader r(path);
  std::vector<Message> out;
  while (auto m = r.next()) out.push_back(*m);
  if (summary != nullptr) *summary = r.summary();
  return out;
}

void expect_equal(const Message& a, const Message& b) {
  EXPECT_EQ(a.channel_id, b.channel_id);
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.log_time, b.log_time);
  EXPECT_EQ(a.publish_time, b.publish_time);
  EXPECT_EQ(a.data, b.data);
}

TEST(McapFormat, Crc32MatchesTheStandardCheckValue) {
  EXPECT_EQ(format::crc32_update(0, "123456789", 9), 0xCBF43926u);
  // Incremental = one shot.
  std::uint32_t c = format::crc32_update(0, "12345", 5);
  EXPECT_EQ(format::crc32_update(c, "6789", 4), 0xCBF43926u);
  EXPECT_EQ(format::crc32_update(0, "", 0), 0u);
}

class McapRoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(McapRoundTrip, EveryMessageSchemaChannelMetadataAndAttachmentReadsBack) {
  TempDir dir;
  const std::string path = dir.file("rt.mcap");
  WriterOptions opt;
  opt.compression = GetParam();
  opt.chunk_size = 4096;
  const Written w = write_sample(path, opt);

  FileSummary s;
  const auto got = read_messages(path, &s);
  ASSERT_EQ(got.size(), w.messages.size()) << s.stopped;
  for (std::size_t i = 0; i < got.size(); ++i) expect_equal(got[i], w.messages[i]);
  EXPECT_TRUE(s.closed_cleanly) << s.stopped;
  EXPECT_EQ(s.stopped, "");
  EXPECT_EQ(s.bytes_read, s.file_size);
  EXPECT_EQ(s.profile, "skyarm");
  EXPECT_EQ(s.library, "skyarm");
  ASSERT_EQ(s.schemas.size(), 2u);
  EXPECT_EQ(s.schemas.at(1).name, "skyarm/msg/PlantState");
  EXPECT_EQ(s.schemas.at(1).encoding, "ros2msg");
  EXPECT_EQ(s.schemas.at(1).data, schema_for("skyarm/msg/PlantState").data);
  ASSERT_EQ(s.channels.size(), 2u);
  EXPECT_EQ(s.channels.at(w.ch1).topic, "skyarm/plant/state");
  EXPECT_EQ(s.channels.at(w.ch1).message_encoding, "cdr");
  EXPECT_EQ(s.channels.at(w.ch1).metadata.at("qos_profile"), "periodic_reader");
  ASSERT_EQ(s.metadata.size(), 1u);
  EXPECT_EQ(s.metadata[0].first, "skyarm.run");
  EXPECT_EQ(s.metadata[0].second.at("scenario"), "paper.yaml");
  ASSERT_EQ(s.attachment_names, std::vector<std::string>{"scenario.yaml"});
  Reader r(path);
  r.read_all();
  EXPECT_EQ(r.attachment("scenario.yaml").value_or(""), "duration: 10\n");
  EXPECT_FALSE(r.attachment("other").has_value());
  EXPECT_EQ(s.compressions, std::vector<std::string>{GetParam() == Compression::kZstd ? "zstd" : ""});
  // read_all is cheap to repeat and does not change the counts.
  EXPECT_EQ(r.read_all().statistics.message_count, w.messages.size());
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapRoundTrip, ::testing::Values(Compression::kNone, Compression::kZstd),
                         [](const auto& info) { return info.param == Compression::kZstd ? "zstd" : "none"; });

TEST(McapWriter, ZstdMakesRepetitiveChunksSmaller) {
  TempDir dir;
  WriterOptions plain, packed;
  packed.compression = Compression::kZstd;
  write_sample(dir.file("a.mcap"), plain, 2000);
  write_sample(dir.file("b.mcap"), packed, 2000);
  EXPECT_LT(test::read_file(dir.file("b.mcap")).size(), test::read_file(dir.file("a.mcap")).size() / 2);
}

TEST(McapWriter, ClosesChunksBySize) {
  TempDir dir;
  WriterOptions opt;
  opt.chunk_size = 1000;
  opt.flush_period = 0;  // no time-based closing
  Writer w(dir.file("size.mcap"), opt);
  auto s = w.add_schema("x", "ros2msg", "uint8 a\n");
  auto c = w.add_channel(s, "t", "cdr");
  Message m;
  m.channel_id = c;
  m.data = std::string(100, 'x');
  for (int i = 0; i < 95; ++i) w.write(m);  // 95 * ~125 bytes: 11 full chunks, one open
  EXPECT_EQ(w.statistics().chunk_count, 11u);
  const auto size_open = test::read_file(dir.file("size.mcap")).size();
  w.close();
  EXPECT_EQ(w.statistics().chunk_count, 12u);
  FileSummary sum;
  EXPECT_EQ(read_messages(dir.file("size.mcap"), &sum).size(), 95u);
  EXPECT_EQ(sum.statistics.chunk_count, 12u);
  EXPECT_GT(size_open, 11u * 1000u);
}

TEST(McapWriter, ClosesAndFlushesChunksByPeriodWhileStillOpen) {
  TempDir dir;
  const std::string path = dir.file("period.mcap");
  WriterOptions opt;
  opt.chunk_size = 1 << 30;
  opt.flush_period = 0.05;
  Writer w(path, opt);
  auto c = w.add_channel(w.add_schema("x", "ros2msg", "uint8 a\n"), "t", "cdr");
  Message m;
  m.channel_id = c;
  m.data = "abc";
  w.write(m);
  w.flush_if_due();  // not due yet (well under 50 ms): nothing written
  EXPECT_EQ(w.statistics().chunk_count, 0u);
  std::this_thread::sleep_for(std::chrono::milliseconds(80));
  w.flush_if_due();  // due: the chunk is closed and on disk
  EXPECT_EQ(w.statistics().chunk_count, 1u);
  m.data = "def";
  w.write(m);  // opens a new chunk (not due)
  std::this_thread::sleep_for(std::chrono::milliseconds(80));
  w.write(m);  // the write itself closes the overdue chunk
  EXPECT_EQ(w.statistics().chunk_count, 2u);

  // A reader on the still-open file sees the three messages of the two closed chunks.
  FileSummary s;
  auto got = read_messages(path, &s);
  ASSERT_EQ(got.size(), 3u) << s.stopped;
  EXPECT_EQ(got[0].data, "abc");
  EXPECT_FALSE(s.closed_cleanly);
  EXPECT_NE(s.stopped.find("without a footer"), std::string::npos) << s.stopped;
  EXPECT_EQ(s.channels.at(c).topic, "t");
}

TEST(McapWriter, SummaryStatisticsAndIndexesAreConsistentWithTheData) {
  TempDir dir;
  const std::string path = dir.file("sum.mcap");
  WriterOptions opt;
  opt.chunk_size = 2048;
  opt.compression = Compression::kZstd;
  const Written w = write_sample(path, opt, 800);
  const std::string b = test::read_file(path);
  ASSERT_EQ(b.substr(0, 8), std::string(reinterpret_cast<const char*>(format::kMagic), 8));
  ASSERT_EQ(b.substr(b.size() - 8), std::string(reinterpret_cast<const char*>(format::kMagic), 8));
  const auto recs = test::walk(b);
  ASSERT_EQ(recs.front().opcode, 0x01);
  ASSERT_EQ(recs.back().opcode, 0x02);
  EXPECT_EQ(recs.back().end() + 8, b.size());

  // Footer -> summary and summary offsets; DataEnd CRC = CRC of everything before it.
  const RawRecord& footer = recs.back();
  const std::uint64_t summary_start = test::le(b, footer.offset + 9, 8);
  const std::uint64_t summary_offset_start = test::le(b, footer.offset + 17, 8);
  const std::uint32_t summary_crc = static_cast<std::uint32_t>(test::le(b, footer.offset + 25, 4));
  EXPECT_EQ(summary_crc, format::crc32_update(0, b.data() + summary_start, footer.offset + 25 - summary_start));
  std::size_t data_end = 0;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    if (recs[i].opcode == 0x0F) data_end = i;
  }
  ASSERT_GT(data_end, 0u);
  EXPECT_EQ(recs[data_end].end(), summary_start);
  EXPECT_EQ(test::le(b, recs[data_end].offset + 9, 4), format::crc32_update(0, b.data(), recs[data_end].offset));

  // Every summary offset names a contiguous group of records of its opcode.
  std::map<std::uint64_t, const RawRecord*> at;
  for (const auto& r : recs) at[r.offset] = &r;
  std::set<int> groups;
  for (const auto& r : recs) {
    if (r.opcode != 0x0E) continue;
    EXPECT_GE(r.offset, summary_offset_start);
    const int op = static_cast<unsigned char>(b[r.offset + 9]);
    std::uint64_t start = test::le(b, r.offset + 10, 8), len = test::le(b, r.offset + 18, 8);
    groups.insert(op);
    for (std::uint64_t p = start; p < start + len;) {
      ASSERT_TRUE(at.count(p)) << "group " << op << " at " << p;
      EXPECT_EQ(at[p]->opcode, op);
      p = at[p]->end();
    }
  }
  EXPECT_EQ(groups, (std::set<int>{0x03, 0x04, 0x08, 0x0A, 0x0B, 0x0D}));

  // Chunk indexes point at chunk records, their message indexes at message index records; the
  // message counts in the chunks add up to the statistics.
  std::size_t chunks = 0, messages_in_chunks = 0;
  for (const auto& r : recs) {
    if (r.opcode == 0x06) {
      ++chunks;
      messages_in_chunks += r.messages;
    }
    if (r.opcode != 0x08) continue;
    const std::uint64_t chunk_start = test::le(b, r.offset + 9 + 16, 8);
    const std::uint64_t chunk_length = test::le(b, r.offset + 9 + 24, 8);
    ASSERT_TRUE(at.count(chunk_start));
    EXPECT_EQ(at[chunk_start]->opcode, 0x06);
    EXPECT_EQ(at[chunk_start]->end() - chunk_start, chunk_length);
    const std::uint64_t map_len = test::le(b, r.offset + 9 + 32, 4);
    for (std::uint64_t p = r.offset + 9 + 36; p < r.offset + 9 + 36 + map_len; p += 10) {
      const std::uint64_t off = test::le(b, p + 2, 8);
      ASSERT_TRUE(at.count(off));
      EXPECT_EQ(at[off]->opcode, 0x07);
      EXPECT_EQ(test::le(b, off + 9, 2), test::le(b, p, 2));  // same channel
    }
  }
  EXPECT_EQ(messages_in_chunks, w.messages.size());
  FileSummary s;
  read_messages(path, &s);
  ASSERT_TRUE(s.recorded_statistics.has_value());
  const Statistics& rs = *s.recorded_statistics;
  EXPECT_EQ(rs.message_count, w.messages.size());
  EXPECT_EQ(rs.message_count, s.statistics.message_count);
  EXPECT_EQ(rs.chunk_count, chunks);
  EXPECT_EQ(rs.chunk_count, s.statistics.chunk_count);
  EXPECT_EQ(rs.schema_count, 2u);
  EXPECT_EQ(rs.channel_count, 2u);
  EXPECT_EQ(rs.metadata_count, 1u);
  EXPECT_EQ(rs.attachment_count, 1u);
  EXPECT_EQ(rs.message_start_time, w.messages.front().log_time);
  EXPECT_EQ(rs.message_end_time, w.messages.back().log_time);
  EXPECT_EQ(rs.channel_message_counts, s.statistics.channel_message_counts);
  EXPECT_EQ(rs.channel_message_counts.at(w.ch2), 267u);  // i % 3 == 0 for i < 800
}

class McapTruncation : public ::testing::TestWithParam<Compression> {};

// Cut at every record boundary and inside every record: the reader returns exactly the
// messages of the chunks that end before the cut, never crashes, and says where it stopped.
TEST_P(McapTruncation, EveryClosedChunkReadsBackAtEveryCut) {
  TempDir dir;
  const std::string path = dir.file("full.mcap");
  WriterOptions opt;
  opt.compression = GetParam();
  opt.chunk_size = 600;
  const Written w = write_sample(path, opt, 60);
  const std::string b = test::read_file(path);
  const auto recs = test::walk(b);
  std::vector<std::uint64_t> cuts;
  for (const auto& r : recs) {
    for (std::uint64_t c : {r.offset, r.offset + 1, r.offset + 9, r.offset + 9 + r.length / 2, r.end() - 1}) {
      if (c < b.size()) cuts.push_back(c);
    }
  }
  cuts.push_back(b.size() - 4);  // inside the closing magic
  cuts.push_back(b.size() - 1);
  const std::string cut_path = dir.file("cut.mcap");
  for (std::uint64_t cut : cuts) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    std::size_t expected = 0;
    for (const auto& r : recs) {
      if (r.opcode == 0x06 && r.end() <= cut) expected += r.messages;
    }
    test::write_file(cut_path, b.substr(0, cut));
    if (cut < 8) {
      EXPECT_THROW(Reader{cut_path}, McapError);
      continue;
    }
    FileSummary s;
    const auto got = read_messages(cut_path, &s);
    ASSERT_EQ(got.size(), expected) << s.stopped;
    for (std::size_t i = 0; i < got.size(); ++i) expect_equal(got[i], w.messages[i]);
    EXPECT_FALSE(s.closed_cleanly);
    EXPECT_FALSE(s.stopped.empty());
    EXPECT_LE(s.bytes_read, cut);
  }
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapTruncation, ::testing::Values(Compression::kNone, Compression::kZstd),
                         [](const auto& info) { return info.param == Compression::kZstd ? "zstd" : "none"; });

TEST(McapReader, ForeignMissingAndEmptyFilesGiveAClearError) {
  TempDir dir;
  test::write_file(dir.file("text.mcap"), "hello, this is not mcap\n");
  test::write_file(dir.file("empty.mcap"), "");
  for (const char* name : {"text.mcap", "empty.mcap"}) {
    try {
      Reader r(dir.file(name));
      ADD_FAILURE() << name << " opened";
    } catch (const McapError& e) {
      EXPECT_NE(std::string(e.what()).find(dir.file(name)), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("not an MCAP file"), std::string::npos) << e.what();
    }
  }
  try {
    Reader r(dir.file("missing.mcap"));
    ADD_FAILURE() << "missing file opened";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("No such file or directory"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Reader{dir.path().string()}, McapError);  // a directory
}

TEST(McapReader, CorruptChunkCrcStopsBeforeItsMessagesAndSaysWhere) {
  TempDir dir;
  const std::string path = dir.file("crc.mcap");
  WriterOptions opt;
  opt.chunk_size = 600;
  write_sample(path, opt, 60, false);
  std::string b = test::read_file(path);
  const auto recs = test::walk(b);
  std::size_t before = 0;
  const RawRecord* second = nullptr;
  for (const auto& r : recs) {
    if (r.opcode != 0x06) continue;
    if (second == nullptr && before > 0) {
      second = &r;
      break;
    }
    before += r.messages;
  }
  ASSERT_NE(second, nullptr);
  b[second->end() - 3] ^= 0x40;  // inside the last message's bytes
  test::write_file(path, b);
  FileSummary s;
  EXPECT_EQ(read_messages(path, &s).size(), before);
  EXPECT_NE(s.stopped.find("CRC mismatch"), std::string::npos) << s.stopped;
  EXPECT_NE(s.stopped.find("byte " + std::to_string(second->offset)), std::string::npos) << s.stopped;
  EXPECT_EQ(s.bytes_read, second->offset);
}

TEST(McapWriter, UnwritablePathErrorNamesTheFileAndTheOsError) {
  try {
    Writer w("/nonexistent-skyarm-dir/run.mcap");
    ADD_FAILURE() << "opened";
  } catch (const McapError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/nonexistent-skyarm-dir/run.mcap"), std::string::npos) << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
  // /dev/full: the header write fails with ENOSPC.
  try {
    Writer w("/dev/full");
    ADD_FAILURE() << "wrote to /dev/full";
  } catch (const McapError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/dev/full"), std::string::npos) << what;
    EXPECT_NE(what.find("No space left on device"), std::string::npos) << what;
  }
}

TEST(McapWriter, UnknownSchemaOrChannelIdIsAnError) {
  TempDir dir;
  Writer w(dir.file("ids.mcap"));
  EXPECT_THROW(w.add_channel(7, "t", "cdr"), McapError);
  Message m;
  m.channel_id = 3;
  EXPECT_THROW(w.write(m), McapError);
}

// A file-size limit (RLIMIT_FSIZE, like a full disk: write() fails) in a child process: the
// writer throws naming the file and the OS error, later calls fail too, and every chunk closed
// before the failure reads back.
TEST(McapWriter, DiskFullFailsTheWriterAndKeepsEveryClosedChunk) {
  TempDir dir;
  const std::string path = dir.file("full.mcap");
  const ChildResult child = run_in_child([&](int fd) {
    ::signal(SIGXFSZ, SIG_IGN);
    rlimit lim{64 * 1024, 64 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    std::string report;
    std::uint32_t chunks = 0;
    try {
      WriterOptions opt;
      opt.chunk_size = 1;  // one message per chunk
      Writer w(path, opt);
      auto c = w.add_channel(w.add_schema("x", "ros2msg", "uint8[] a\n"), "t", "cdr");
      Message m;
      m.channel_id = c;
      m.data = std::string(1000, 'y');
      for (int i = 0; i < 1000; ++i) {
        m.sequence = static_cast<std::uint32_t>(i);
        w.write(m);
        chunks = w.statistics().chunk_count;
      }
      report = "no error";
    } catch (const McapError& e) {
      report = std::to_string(chunks) + "|" + e.what();
    }
    send(fd, report);
  });
  ASSERT_TRUE(child.status >= 0 && WIFEXITED(child.status)) << child.report;
  const std::string& report = child.report;
  const auto bar = report.find('|');
  ASSERT_NE(bar, std::string::npos) << report;
  const std::size_t chunks = std::stoul(report.substr(0, bar));
  const std::string what = report.substr(bar + 1);
  EXPECT_NE(what.find(path), std::string::npos) << what;
  EXPECT_NE(what.find("File too large"), std::string::npos) << what;
  EXPECT_GT(chunks, 30u);
  FileSummary s;
  const auto got = read_messages(path, &s);
  EXPECT_EQ(got.size(), chunks) << s.stopped;
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].sequence, i);
  EXPECT_FALSE(s.closed_cleanly);
  EXPECT_NE(s.stopped.find("truncated"), std::string::npos) << s.stopped;
}

// messages_in_file() after a failure is exactly what a reader gets back, wherever the disk
// fills: inside a chunk record (its messages are lost) or inside the message indexes after it
// (the chunk is whole, so its messages read). A child process sweeps the file-size limit over
// two chunk periods in 13-byte steps, one fresh file per limit.
TEST(McapWriter, MessagesInFileIsWhatAReaderGetsWhereverTheDiskFills) {
  TempDir dir;
  const ChildResult child = run_in_child([&](int fd) {
    ::signal(SIGXFSZ, SIG_IGN);
    std::string report;
    int cases = 0, in_chunk = 0, after_chunk = 0;
    for (rlim_t limit = 20000; limit < 20000 + 2 * 4400; limit += 13, ++cases) {
      const std::string path = dir.file("sweep.mcap");
      std::uint64_t in_file = 0, accepted = 0;
      bool failed = false;
      rlimit lim{RLIM_INFINITY, RLIM_INFINITY};
      ::setrlimit(RLIMIT_FSIZE, &lim);
      {
        WriterOptions opt;
        opt.chunk_size = 4000;  // ~8 messages a chunk
        std::unique_ptr<Writer> w;
        try {
          w = std::make_unique<Writer>(path, opt);
          const auto schema = w->add_schema("x", "ros2msg", "uint8[] a\n");
          const std::uint16_t channels[2] = {w->add_channel(schema, "a", "cdr"), w->add_channel(schema, "b", "cdr")};
          lim.rlim_cur = limit;
          ::setrlimit(RLIMIT_FSIZE, &lim);
          Message m;
          m.data = std::string(480, 'z');
          for (std::uint32_t i = 0; i < 200; ++i) {
            m.channel_id = channels[i % 2];
            m.sequence = i;
            m.log_time = i;
            w->write(m);
          }
        } catch (const McapError&) {
          failed = true;
        }
        if (w) {
          in_file = w->messages_in_file();
          accepted = w->statistics().message_count;
        }
      }
      lim.rlim_cur = RLIM_INFINITY;
      ::setrlimit(RLIMIT_FSIZE, &lim);
      const std::size_t got = read_messages(path).size();
      (in_file < accepted ? in_chunk : after_chunk) += 1;
      if (!failed || got != in_file || in_file > accepted) {
        report += "limit " + std::to_string(limit) + ": failed " + std::to_string(failed) + ", read " +
                  std::to_string(got) + ", messages_in_file " + std::to_string(in_file) + ", accepted " +
                  std::to_string(accepted) + "\n";
      }
      ::unlink(path.c_str());
    }
    report += "cases " + std::to_string(cases);
    // Both places must have been hit: inside a chunk record (its messages are not in the file)
    // and after one (the message indexes: every accepted message is in the file).
    if (in_chunk == 0 || after_chunk == 0) {
      report += ", in a chunk " + std::to_string(in_chunk) + ", after one " + std::to_string(after_chunk);
    }
    send(fd, report);
  });
  ASSERT_TRUE(child.status >= 0 && WIFEXITED(child.status)) << child.report;
  EXPECT_EQ(child.report, "cases 677");
}

TEST(McapWriter, SigkilledWriterLeavesEveryFlushedChunkReadable) {
  TempDir dir;
  const std::string path = dir.file("killed.mcap");
  const ChildResult child = run_in_child([&](int fd) {
    WriterOptions opt;
    opt.flush_period = 0.2;
    opt.compression = Compression::kZstd;
    Writer w(path, opt);
    auto c = w.add_channel(w.add_schema("x", "ros2msg", "uint8[] a\n"), "t", "cdr");
    Message m;
    m.channel_id = c;
    for (std::uint32_t i = 0; i < 20; ++i) {
      m.sequence = i;
      m.data = payload(i);
      w.write(m);
      if (i == 14) {
        std::this_thread::sleep_for(std::chrono::milliseconds(250));
        w.flush_if_due();  // messages 0..14 are flushed; 15..19 stay in the open chunk
      }
    }
    send(fd, std::to_string(w.statistics().chunk_count));
    ::close(fd);
    ::raise(SIGKILL);
  });
  ASSERT_TRUE(child.status >= 0 && WIFSIGNALED(child.status)) << child.report;
  const std::string& chunks = child.report;
  ASSERT_FALSE(chunks.empty());
  FileSummary s;
  const auto got = read_messages(path, &s);
  EXPECT_EQ(s.statistics.chunk_count, std::stoul(chunks)) << s.stopped;  // every closed chunk
  ASSERT_GE(got.size(), 15u) << s.stopped;
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].data, payload(i));
  EXPECT_FALSE(s.closed_cleanly);
}

TEST(McapSchemas, EverySkyArmTypeHasARos2MsgSchemaWithItsNestedTypes) {
  for (const char* t : {"PlantState", "PlantTruth", "PlantStatus", "ReferenceSegment", "DisturbanceEstimate",
                        "ObserverStatus", "ControlCommand", "ControllerStatus", "SimControl", "SwitchRequest",
                        "MonitorAlarm"}) {
    SCOPED_TRACE(t);
    const MessageSchema& s = schema_for(std::string("skyarm::msg::") + t);
    EXPECT_EQ(s.name, std::string("skyarm/msg/") + t);
    EXPECT_EQ(&schema_for(s.name), &s);
    EXPECT_EQ(s.encoding, "ros2msg");
    EXPECT_NE(s.data.find("skyarm/SampleHeader header\n"), std::string::npos) << s.data;
    EXPECT_NE(s.data.find("\n" + std::string(80, '=') + "\nMSG: skyarm/SampleHeader\n"), std::string::npos);
    EXPECT_NE(s.data.find("string<=64 source_id"), std::string::npos);
  }
  const std::string& st = schema_for("PlantState").data;
  EXPECT_NE(st.find("float64[<=32] eta "), std::string::npos) << st;
  EXPECT_NE(st.find("bool saturated"), std::string::npos) << st;
  const std::string& ps = schema_for("skyarm/msg/PlantStatus").data;
  EXPECT_NE(ps.find("uint32 PLANT_SAFE=2\n"), std::string::npos) << ps;
  EXPECT_NE(ps.find("uint32 mode\n"), std::string::npos) << ps;
  // A sequence of structs, and its element's definition after it.
  const std::string& rs = schema_for("skyarm/msg/ReferenceSegment").data;
  EXPECT_NE(rs.find("skyarm/ReferenceTerm[<=256] terms\n"), std::string::npos) << rs;
  EXPECT_NE(rs.find("MSG: skyarm/ReferenceTerm\n"), std::string::npos) << rs;
  EXPECT_EQ(find_schema("std_msgs/msg/String"), nullptr);
  EXPECT_THROW(schema_for("std_msgs/msg/String"), std::invalid_argument);
}

}  // namespace
}  // namespace skyarm::mcap

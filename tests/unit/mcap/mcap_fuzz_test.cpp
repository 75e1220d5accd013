// Fuzz: a few hundred deterministic (seeded) mutations of valid MCAP files: bit flips,
// truncation, record-length corruption, field corruption, byte-range deletion/duplication;
// each read with skyarm::mcap::Reader, `skyarm info`'s inspect()/format_info() and (DDS
// builds) `skyarm export`'s export_csv(). This executable compiles its OWN copy of the reader,
// writer, info and export sources with -fsanitize=address,undefined (tests/unit/mcap/
// CMakeLists.txt), so any out-of-bounds read, overflow or UB aborts the test; the normal build
// stays uninstrumented. Every outcome must be a clean read, a partial read that says where it
// stopped, or an McapError / std::invalid_argument: never a crash.

#include <cstdint>
#include <iostream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "common/mcap/mcap.h"
#include "common/mcap/schemas.h"
#include "tests/unit/mcap/mcap_test_util.h"
#include "tools/mcap/info.h"
#ifdef SKYARM_MCAP_FUZZ_WITH_EXPORT
#include "tools/mcap/export.h"
#include "tools/mcap/fill.h"
#endif

// Leak checking is off: LeakSanitizer needs ptrace, which containers often forbid, and leaks
// are not what this test is about. Errors abort (a crash would be a test failure anyway).
extern "C" const char* __asan_default_options() { return "detect_leaks=0:abort_on_error=1"; }
extern "C" const char* __ubsan_default_options() { return "halt_on_error=1:print_stacktrace=1"; }

namespace skyarm::mcap {
namespace {

using test::TempDir;

/// A valid file with real SkyArm payloads (DDS builds) or CDR-shaped bytes, several chunks,
/// metadata and an attachment. Deterministic: no time-based chunk closing.
std::string make_base(const std::string& path, Compression compression) {
  WriterOptions opt;
  opt.compression = compression;
  opt.chunk_size = 1500;
  opt.flush_period = 0;
  Writer w(path, opt);
  std::vector<std::uint16_t> channels;
#ifdef SKYARM_MCAP_FUZZ_WITH_EXPORT
  tools::Filler filler(3);
  const auto& types = tools::filled_types();
  for (const auto& t : types) {
    const auto& s = schema_for(t.schema_name);
    channels.push_back(w.add_channel(w.add_schema(s.name, s.encoding, s.data), "fuzz/" + s.name, "cdr"));
  }
#else
  const auto& s = schema_for("PlantState");
  channels.push_back(w.add_channel(w.add_schema(s.name, s.encoding, s.data), "fuzz/state", "cdr"));
#endif
  w.add_metadata("skyarm.run", {{"scenario", "fuzz"}});
  w.add_attachment("a.txt", "text/plain", "attached", 1, 2);
  std::mt19937_64 rng(11);
  for (std::uint32_t i = 0; i < 60; ++i) {
    Message m;
    m.channel_id = channels[i % channels.size()];
    m.sequence = i;
    m.log_time = 1000 + i;
    m.publish_time = 999 + i;
#ifdef SKYARM_MCAP_FUZZ_WITH_EXPORT
    m.data = types[i % types.size()].make_payload(filler);
#else
    m.data = std::string("\x00\x01\x00\x00", 4);
    for (int k = 0; k < 40; ++k) m.data.push_back(static_cast<char>(rng()));
#endif
    w.write(m);
  }
  w.close();
  return test::read_file(path);
}

/// Sets every chunk's CRC to 0 ("not computed"), so corruption inside chunks reaches the
/// record parser instead of being caught by the CRC.
std::string without_chunk_crcs(std::string b) {
  for (const auto& r : test::walk(b)) {
    if (r.opcode == 0x06) {
      for (int k = 0; k < 4; ++k) b[r.offset + 9 + 24 + k] = 0;
    }
  }
  return b;
}

void put_le(std::string& b, std::size_t off, std::uint64_t v, int n) {
  for (int i = 0; i < n && off + i < b.size(); ++i) b[off + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}

std::uint64_t nasty(std::mt19937_64& rng, std::uint64_t near) {
  switch (rng() % 8) {
    case 0: return 0;
    case 1: return near + 1;
    case 2: return near > 0 ? near - 1 : 0;
    case 3: return 0xFFFFFFFFFFFFFFFFull;
    case 4: return 0x8000000000000000ull;
    case 5: return 0xFFFFFFFFull;
    case 6: return near * 2 + 7;
    default: return rng();
  }
}

std::string mutate(const std::string& base, std::mt19937_64& rng, int kind) {
  std::string b = base;
  const auto recs = test::walk(base);
  switch (kind) {
    case 0: {  // bit flips
      const int n = 1 + static_cast<int>(rng() % 8);
      for (int i = 0; i < n; ++i) b[rng() % b.size()] ^= static_cast<char>(1u << (rng() % 8));
      break;
    }
    case 1:  // truncation
      b.resize(rng() % b.size());
      break;
    case 2: {  // a top-level record's length field
      const auto& r = recs[rng() % recs.size()];
      put_le(b, r.offset + 1, nasty(rng, r.length), 8);
      break;
    }
    case 3: {  // a u32 / u64 field inside a record's first 64 content bytes (string, map, size fields)
      const auto& r = recs[rng() % recs.size()];
      if (r.length == 0) break;
      const std::size_t off = r.offset + 9 + rng() % std::min<std::uint64_t>(r.length, 64);
      put_le(b, off, nasty(rng, 16), (rng() & 1) ? 4 : 8);
      break;
    }
    case 4: {  // delete a byte range
      const std::size_t at = rng() % b.size();
      b.erase(at, std::min<std::size_t>(b.size() - at, 1 + rng() % 64));
      break;
    }
    default: {  // duplicate a byte range
      const std::size_t at = rng() % b.size();
      const std::string piece = b.substr(at, 1 + rng() % 64);
      b.insert(at, piece);
      break;
    }
  }
  return b;
}

TEST(McapFuzz, MutatedFilesNeverCrashTheReaderInfoOrExport) {
  TempDir dir("/dev/shm");  // thousands of small files: keep them off the disk
  const std::vector<std::string> bases = {
      make_base(dir.file("none.mcap"), Compression::kNone),
      make_base(dir.file("zstd.mcap"), Compression::kZstd),
      without_chunk_crcs(make_base(dir.file("nocrc.mcap"), Compression::kNone)),
  };
  // The bases themselves read cleanly (the CRC-less one too: 0 means "not computed").
  for (std::size_t i = 0; i < bases.size(); ++i) {
    test::write_file(dir.file("base.mcap"), bases[i]);
    Reader r(dir.file("base.mcap"));
    const auto& s = r.read_all();
    ASSERT_TRUE(s.closed_cleanly) << i << ": " << s.stopped;
    ASSERT_EQ(s.statistics.message_count, 60u);
  }

  std::mt19937_64 rng(20261215);
  const int kMutations = 420;
  int clean = 0, partial = 0, rejected = 0;
  const std::string path = dir.file("mutant.mcap");
  for (int i = 0; i < kMutations; ++i) {
    const std::string& base = bases[static_cast<std::size_t>(i) % bases.size()];
    const int kind = static_cast<int>((static_cast<unsigned>(i) / bases.size()) % 6);
    test::write_file(path, mutate(base, rng, kind));
    SCOPED_TRACE("mutation " + std::to_string(i) + " kind " + std::to_string(kind));
    // 1. The reader, message by message.
    try {
      Reader r(path);
      std::uint64_t n = 0;
      while (auto m = r.next()) {
        ++n;
        ASSERT_LE(m->data.size(), base.size() * 2);
      }
      const FileSummary& s = r.summary();
      EXPECT_EQ(s.statistics.message_count, n);
      EXPECT_LE(s.bytes_read, s.file_size);
      EXPECT_EQ(s.closed_cleanly, s.stopped.empty()) << s.stopped;  // partial reads say why
      (s.closed_cleanly ? clean : partial) += 1;
      // read_all after next() changes nothing.
      EXPECT_EQ(r.read_all().statistics.message_count, n);
    } catch (const McapError& e) {
      ++rejected;
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    // 2. `skyarm info`.
    try {
      const auto report = tools::inspect(path);
      const std::string text = tools::format_info(report);
      EXPECT_NE(text.find("closed cleanly:"), std::string::npos);
    } catch (const McapError&) {
    }
#ifdef SKYARM_MCAP_FUZZ_WITH_EXPORT
    // 3. `skyarm export` (payload decoding through the fastddsgen types).
    try {
      const auto result = tools::export_csv(path, dir.file("csv"), {});
      for (const auto& t : result.topics) EXPECT_LE(t.rows, 60u);
    } catch (const McapError&) {
    } catch (const std::invalid_argument&) {
    }
#endif
  }
  std::cout << "mutations: " << kMutations << ", clean reads " << clean << ", partial reads " << partial
            << ", rejected at open " << rejected << "\n";
  EXPECT_EQ(clean + partial + rejected, kMutations);
  EXPECT_GT(partial, kMutations / 3);  // most mutations are detected
}

}  // namespace
}  // namespace skyarm::mcap

#pragma once
/// @file
/// Helpers for the MCAP tests: a temporary directory removed on destruction (also when a test
/// fails), whole-file I/O, and an independent top-level record walker (written from the spec,
/// sharing no code with common/mcap's reader) used to check the writer's layout.

#include <stdlib.h>
#include <unistd.h>
#include <zstd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace skyarm::mcap::test {

class TempDir {
 public:
  /// Under `base` if given and a directory (e.g. /dev/shm: no disk I/O), else $TMPDIR or /tmp.
  explicit TempDir(const std::string& base = "") {
    std::error_code ec;
    const std::filesystem::path root =
        !base.empty() && std::filesystem::is_directory(base, ec) ? std::filesystem::path(base)
                                                                  : std::filesystem::temp_directory_path();
    std::string tmpl = (root / "skyarm-mcap-test-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::uint64_t le(const std::string& b, std::size_t off, int n) {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b.at(off + i));
  return v;
}

struct RawRecord {
  std::uint8_t opcode = 0;
  std::uint64_t offset = 0;  ///< of the opcode byte
  std::uint64_t length = 0;  ///< content length
  std::uint64_t end() const { return offset + 9 + length; }
  std::size_t messages = 0;  ///< for chunks: message records inside
};

/// Walks the top-level records after the magic until the footer (inclusive).
inline std::vector<RawRecord> walk(const std::string& b) {
  std::vector<RawRecord> out;
  std::size_t pos = 8;
  while (pos + 9 <= b.size()) {
    RawRecord r;
    r.opcode = static_cast<std::uint8_t>(b[pos]);
    r.offset = pos;
    r.length = le(b, pos + 1, 8);
    if (r.end() > b.size()) throw std::runtime_error("walk: record past the end");
    if (r.opcode == 0x06) {
      // Chunk: start u64, end u64, usize u64, crc u32, compression string, records u64+bytes.
      std::size_t p = pos + 9 + 28;
      const std::size_t clen = le(b, p, 4);
      const std::string compression = b.substr(p + 4, clen);
      p += 4 + clen;
      const std::size_t rlen = le(b, p, 8);
      std::string records = b.substr(p + 8, rlen);
      if (compression == "zstd") {
        std::string outbuf(le(b, pos + 9 + 16, 8), '\0');
        std::size_t n = ZSTD_decompress(outbuf.data(), outbuf.size(), records.data(), records.size());
        if (ZSTD_isError(n)) throw std::runtime_error("walk: zstd");
        records = outbuf;
      }
      for (std::size_t q = 0; q + 9 <= records.size(); q += 9 + le(records, q + 1, 8)) {
        if (records[q] == 0x05) ++r.messages;
      }
    }
    out.push_back(r);
    pos = r.end();
    if (r.opcode == 0x02) break;
  }
  return out;
}

}  // namespace skyarm::mcap::test

/// @file
/// The MCAP reader (see mcap.h): a front-to-back streaming reader that never trusts a length.
///
/// The file is read through pread() record by record; a record's length is checked against
/// the bytes left in the file before anything is allocated. A chunk is decompressed whole
/// (its uncompressed size is checked against the zstd frame header first, and capped at
/// kMaxChunkSize) and its CRC verified before any of its messages is returned, so a corrupted
/// chunk yields no message at all. Where reading stops, `stopped` says why and `bytes_read`
/// is the offset of the first byte not accepted. Unknown opcodes are skipped, as the spec
/// asks. Only compression "" and "zstd" are supported; another stops the read with that name.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#define ZSTD_STATIC_LINKING_ONLY  // ZSTD_decompressBound
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "common/mcap/format.h"
#include "common/mcap/mcap.h"

namespace skyarm::mcap {

using namespace format;

namespace {

constexpr std::uint64_t kMaxChunkSize = 1ull << 30;     // 1 GiB uncompressed
constexpr std::uint64_t kMaxRecordInMemory = 1ull << 31;  // a single non-chunk record

std::string at(std::uint64_t off) { return "byte " + std::to_string(off); }

bool parse_map(Cursor& c, std::map<std::string, std::string>& out, const char* what) {
  std::uint32_t len = 0;
  if (!c.u32(len)) return false;
  Cursor m(nullptr, 0);
  if (!c.sub(m, len, what)) return false;
  while (m.remaining() > 0) {
    std::string k, v;
    if (!m.string(k, what) || !m.string(v, what)) {
      c = m;  // carry the error
      return false;
    }
    out[k] = v;
  }
  return true;
}

}  // namespace

struct Reader::Impl {
  std::string path;
  int fd = -1;
  std::uint64_t size = 0;
  std::uint64_t pos = 0;  // next record in the file
  bool done = false;
  bool header_seen = false;
  bool data_end_seen = false;
  std::uint64_t data_end_offset = 0;
  FileSummary summary;
  std::map<std::string, std::string> attachments;

  // The chunk being iterated.
  std::string chunk;
  std::uint64_t chunk_file_offset = 0;
  std::size_t chunk_pos = 0;
  bool in_chunk = false;

  void stop(const std::string& why, std::uint64_t offset) {
    if (summary.stopped.empty()) summary.stopped = why;
    summary.bytes_read = offset;
    done = true;
    in_chunk = false;
  }

  bool read_at(std::uint64_t off, void* dst, std::size_t n) {
    auto* p = static_cast<char*>(dst);
    while (n > 0) {
      ssize_t r = ::pread(fd, p, n, static_cast<off_t>(off));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) return false;
      p += r;
      off += static_cast<std::uint64_t>(r);
      n -= static_cast<std::size_t>(r);
    }
    return true;
  }

  void count_message(const Message& m) {
    Statistics& s = summary.statistics;
    if (s.message_count == 0) {
      s.message_start_time = s.message_end_time = m.log_time;
    } else {
      if (m.log_time < s.message_start_time) s.message_start_time = m.log_time;
      if (m.log_time > s.message_end_time) s.message_end_time = m.log_time;
    }
    s.message_count += 1;
    s.channel_message_counts[m.channel_id] += 1;
  }

  bool parse_schema(Cursor& c, std::string& err) {
    Schema s;
    std::uint32_t len = 0;
    if (!c.u16(s.id) || !c.string(s.name, "schema name") || !c.string(s.encoding, "schema encoding") ||
        !c.u32(len) || !c.bytes(s.data, len, "schema data")) {
      err = c.error();
      return false;
    }
    if (s.id == 0) {
      err = "schema id 0 is reserved";
      return false;
    }
    if (summary.schemas.count(s.id) == 0) {
      summary.schemas[s.id] = s;
      summary.statistics.schema_count = static_cast<std::uint16_t>(summary.schemas.size());
    }
    return true;
  }

  bool parse_channel(Cursor& c, std::string& err) {
    Channel ch;
    if (!c.u16(ch.id) || !c.u16(ch.schema_id) || !c.string(ch.topic, "channel topic") ||
        !c.string(ch.message_encoding, "channel message encoding") ||
        !parse_map(c, ch.metadata, "channel metadata")) {
      err = c.error();
      return false;
    }
    if (summary.channels.count(ch.id) == 0) {
      summary.channels[ch.id] = ch;
      summary.statistics.channel_count = static_cast<std::uint32_t>(summary.channels.size());
    }
    return true;
  }

  static bool parse_message(Cursor& c, Message& m, std::string& err) {
    if (!c.u16(m.channel_id) || !c.u32(m.sequence) || !c.u64(m.log_time) || !c.u64(m.publish_time)) {
      err = c.error();
      return false;
    }
    c.bytes(m.data, c.remaining(), "message data");
    return true;
  }

  bool parse_statistics(Cursor& c, std::string& err) {
    Statistics s;
    std::uint32_t len = 0;
    if (!c.u64(s.message_count) || !c.u16(s.schema_count) || !c.u32(s.channel_count) ||
        !c.u32(s.attachment_count) || !c.u32(s.metadata_count) || !c.u32(s.chunk_count) ||
        !c.u64(s.message_start_time) || !c.u64(s.message_end_time) || !c.u32(len)) {
      err = c.error();
      return false;
    }
    Cursor m(nullptr, 0);
    if (!c.sub(m, len, "statistics channel counts")) {
      err = c.error();
      return false;
    }
    while (m.remaining() > 0) {
      std::uint16_t id = 0;
      std::uint64_t n = 0;
      if (!m.u16(id) || !m.u64(n)) {
        err = m.error();
        return false;
      }
      s.channel_message_counts[id] = n;
    }
    summary.recorded_statistics = s;
    return true;
  }

  /// Loads and verifies a chunk; on success in_chunk is set.
  bool load_chunk(Cursor& c, std::uint64_t record_offset, std::string& err) {
    std::uint64_t start = 0, end = 0, usize = 0, rlen = 0;
    std::uint32_t crc = 0;
    std::string compression;
    if (!c.u64(start) || !c.u64(end) || !c.u64(usize) || !c.u32(crc) ||
        !c.string(compression, "chunk compression") || !c.u64(rlen)) {
      err = c.error();
      return false;
    }
    if (rlen > c.remaining()) {
      err = "records length " + std::to_string(rlen) + " exceeds the record (" + std::to_string(c.remaining()) +
            " bytes left)";
      return false;
    }
    if (usize > kMaxChunkSize) {
      err = "uncompressed size " + std::to_string(usize) + " exceeds this reader's limit of " +
            std::to_string(kMaxChunkSize);
      return false;
    }
    const auto* src = c.here();
    std::string out;
    if (compression.empty()) {
      if (usize != rlen) {
        err = "uncompressed size " + std::to_string(usize) + " differs from the records length " +
              std::to_string(rlen);
        return false;
      }
      out.assign(reinterpret_cast<const char*>(src), static_cast<std::size_t>(rlen));
    } else if (compression == "zstd") {
      unsigned long long fsize = ZSTD_getFrameContentSize(src, static_cast<std::size_t>(rlen));
      if (fsize == ZSTD_CONTENTSIZE_ERROR) {
        err = "not a zstd frame";
        return false;
      }
      if (fsize == ZSTD_CONTENTSIZE_UNKNOWN) {
        // No content size in the frame header: bound what the frame can decompress to
        // before allocating the chunk's claimed size.
        unsigned long long bound = ZSTD_decompressBound(src, static_cast<std::size_t>(rlen));
        if (bound == ZSTD_CONTENTSIZE_ERROR || usize > bound) {
          err = "uncompressed size " + std::to_string(usize) + " is more than the zstd data can hold";
          return false;
        }
      } else if (fsize != usize) {
        err = "zstd frame content size " + std::to_string(fsize) + " differs from the chunk's uncompressed size " +
              std::to_string(usize);
        return false;
      }
      out.resize(static_cast<std::size_t>(usize));
      std::size_t n = ZSTD_decompress(out.data(), out.size(), src, static_cast<std::size_t>(rlen));
      if (ZSTD_isError(n)) {
        err = std::string("zstd decompression failed: ") + ZSTD_getErrorName(n);
        return false;
      }
      if (n != usize) {
        err = "decompressed " + std::to_string(n) + " bytes, the chunk says " + std::to_string(usize);
        return false;
      }
    } else {
      err = "compression '" + compression + "' is not supported by this reader (only \"\" and zstd)";
      return false;
    }
    if (crc != 0) {
      std::uint32_t actual = crc32_update(0, out.data(), out.size());
      if (actual != crc) {
        err = "uncompressed CRC mismatch (record says " + std::to_string(crc) + ", data gives " +
              std::to_string(actual) + ")";
        return false;
      }
    }
    bool known = false;
    for (const auto& k : summary.compressions) known = known || k == compression;
    if (!known) summary.compressions.push_back(compression);
    chunk = std::move(out);
    chunk_pos = 0;
    chunk_file_offset = record_offset;
    in_chunk = true;
    summary.statistics.chunk_count += 1;
    return true;
  }

  /// Next message from the open chunk; false at its end or on an error (then stopped).
  bool next_in_chunk(Message& m) {
    const auto* base = reinterpret_cast<const unsigned char*>(chunk.data());
    while (chunk_pos < chunk.size()) {
      const std::size_t left = chunk.size() - chunk_pos;
      const std::string where = "chunk at " + at(chunk_file_offset) + ", inner offset " + std::to_string(chunk_pos);
      if (left < kRecordPrefix) {
        stop("corrupt " + where + ": " + std::to_string(left) + " trailing bytes", chunk_file_offset);
        return false;
      }
      const std::uint8_t op = base[chunk_pos];
      const std::uint64_t len = get_u64(base + chunk_pos + 1);
      if (len > left - kRecordPrefix) {
        stop("corrupt " + where + ": " + opcode_name(op) + " record needs " + std::to_string(len) + " bytes, " +
                 std::to_string(left - kRecordPrefix) + " left",
             chunk_file_offset);
        return false;
      }
      Cursor c(base + chunk_pos + kRecordPrefix, static_cast<std::size_t>(len));
      chunk_pos += kRecordPrefix + static_cast<std::size_t>(len);
      std::string err;
      bool ok = true;
      if (op == kMessage) {
        ok = parse_message(c, m, err);
        if (ok) {
          count_message(m);
          return true;
        }
      } else if (op == kSchema) {
        ok = parse_schema(c, err);
      } else if (op == kChannel) {
        ok = parse_channel(c, err);
      }  // anything else inside a chunk is skipped
      if (!ok) {
        stop("corrupt " + opcode_name(op) + " record in the " + where + ": " + err, chunk_file_offset);
        return false;
      }
    }
    in_chunk = false;
    return false;
  }

  /// Handles one top-level record. Returns true and fills `m` if it is a message.
  bool step(Message& m) {
    const std::uint64_t left = size - pos;
    if (left == 0) {
      stop("file ends at " + at(pos) + " without a footer (not closed cleanly)", pos);
      return false;
    }
    if (left < kRecordPrefix) {
      stop("truncated at " + at(pos) + " inside a record prefix (needs 9 bytes, " + std::to_string(left) + " left)",
           pos);
      return false;
    }
    unsigned char prefix[kRecordPrefix];
    if (!read_at(pos, prefix, kRecordPrefix)) {
      stop("read error at " + at(pos) + ": " + std::strerror(errno), pos);
      return false;
    }
    const std::uint8_t op = prefix[0];
    const std::uint64_t len = get_u64(prefix + 1);
    const std::string name = opcode_name(op);
    if (len > left - kRecordPrefix) {
      stop("truncated at " + at(pos) + " inside a " + name + " record (needs " + std::to_string(len) + " bytes, " +
               std::to_string(left - kRecordPrefix) + " left)",
           pos);
      return false;
    }
    if (!header_seen && op != kHeader) {
      stop("the first record at " + at(pos) + " is a " + name + " record, not a header", pos);
      return false;
    }
    const std::uint64_t record_offset = pos;
    const std::uint64_t next_pos = pos + kRecordPrefix + len;
    // Records whose content we do not need are skipped without reading them.
    const bool wanted = op == kHeader || op == kFooter || op == kSchema || op == kChannel || op == kMessage ||
                        op == kChunk || op == kAttachment || op == kStatistics || op == kMetadata ||
                        op == kDataEnd;
    if (!wanted) {
      pos = next_pos;
      summary.bytes_read = pos;
      return false;
    }
    if (len > kMaxRecordInMemory) {
      stop("the " + name + " record at " + at(pos) + " is " + std::to_string(len) + " bytes, over this reader's limit",
           pos);
      return false;
    }
    std::string content(static_cast<std::size_t>(len), '\0');
    if (len > 0 && !read_at(pos + kRecordPrefix, content.data(), content.size())) {
      stop("read error at " + at(pos) + ": " + std::strerror(errno), pos);
      return false;
    }
    Cursor c(reinterpret_cast<const unsigned char*>(content.data()), content.size());
    std::string err;
    bool ok = true;
    bool is_message = false;
    switch (op) {
      case kHeader:
        if (header_seen) break;  // a repeated header is ignored
        ok = c.string(summary.profile, "header profile") && c.string(summary.library, "header library");
        if (!ok) err = c.error();
        header_seen = true;
        break;
      case kSchema:
        ok = parse_schema(c, err);
        break;
      case kChannel:
        ok = parse_channel(c, err);
        break;
      case kMessage:
        ok = parse_message(c, m, err);
        if (ok) {
          count_message(m);
          is_message = true;
        }
        break;
      case kChunk:
        ok = load_chunk(c, record_offset, err);
        break;
      case kMetadata: {
        std::string n;
        std::map<std::string, std::string> entries;
        ok = c.string(n, "metadata name") && parse_map(c, entries, "metadata map");
        if (!ok) {
          err = c.error();
        } else {
          summary.metadata.emplace_back(n, std::move(entries));
          summary.statistics.metadata_count += 1;
        }
        break;
      }
      case kAttachment: {
        std::uint64_t log_time = 0, create_time = 0, dlen = 0;
        std::uint32_t crc = 0;
        std::string n, media, data;
        ok = c.u64(log_time) && c.u64(create_time) && c.string(n, "attachment name") &&
             c.string(media, "attachment media type") && c.u64(dlen) && c.bytes(data, dlen, "attachment data");
        const std::size_t crc_end = c.position();
        ok = ok && c.u32(crc);
        if (!ok) {
          err = c.error();
        } else if (crc != 0 && crc32_update(0, content.data(), crc_end) != crc) {
          ok = false;
          err = "attachment CRC mismatch";
        } else {
          summary.attachment_names.push_back(n);
          attachments[n] = std::move(data);
          summary.statistics.attachment_count += 1;
        }
        break;
      }
      case kStatistics:
        ok = parse_statistics(c, err);
        break;
      case kDataEnd:
        data_end_seen = true;
        data_end_offset = record_offset;
        break;
      case kFooter: {
        std::uint64_t summary_start = 0, summary_offset_start = 0;
        std::uint32_t crc = 0;
        ok = c.u64(summary_start) && c.u64(summary_offset_start) && c.u32(crc);
        if (!ok) {
          err = c.error();
          break;
        }
        const std::uint64_t end = next_pos;
        unsigned char magic[kMagicSize];
        if (size - end != kMagicSize || !read_at(end, magic, kMagicSize) ||
            std::memcmp(magic, kMagic, kMagicSize) != 0) {
          stop("footer at " + at(record_offset) + " is not followed by the closing magic at the end of the file",
               record_offset);
          return false;
        }
        bool consistent = true;
        if (summary_start != 0 && (summary_start > record_offset ||
                                   (data_end_seen && summary_start != data_end_offset + kRecordPrefix + 4))) {
          consistent = false;
        }
        if (crc != 0 && summary_start != 0 && summary_start <= record_offset) {
          // CRC over the summary start through the footer's summary_offset_start field.
          const std::uint64_t n = record_offset + kRecordPrefix + 16 - summary_start;
          std::uint32_t actual = 0;
          std::string buf;
          std::uint64_t off = summary_start, rem = n;
          while (rem > 0 && consistent) {
            const std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(rem, 1 << 20));
            buf.resize(k);
            if (!read_at(off, buf.data(), k)) consistent = false;
            actual = crc32_update(actual, buf.data(), k);
            off += k;
            rem -= k;
          }
          if (actual != crc) consistent = false;
        }
        if (!consistent) {
          stop("the footer at " + at(record_offset) + " does not match the summary (summary start or CRC wrong)",
               record_offset);
          return false;
        }
        summary.closed_cleanly = true;
        pos = size;
        summary.bytes_read = size;
        done = true;
        return false;
      }
      default:
        break;
    }
    if (!ok) {
      stop("corrupt " + name + " record at " + at(record_offset) + ": " + err, record_offset);
      return false;
    }
    pos = next_pos;
    summary.bytes_read = pos;
    return is_message;
  }
};

Reader::Reader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (impl_->fd < 0) {
    int err = errno;
    throw McapError("mcap: cannot open " + path + ": " + std::strerror(err));
  }
  struct stat st {};
  if (::fstat(impl_->fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(impl_->fd);
    impl_->fd = -1;
    throw McapError("mcap: " + path + " is not a regular file");
  }
  impl_->size = static_cast<std::uint64_t>(st.st_size);
  impl_->summary.file_size = impl_->size;
  unsigned char magic[kMagicSize];
  if (impl_->size < kMagicSize || !impl_->read_at(0, magic, kMagicSize) ||
      std::memcmp(magic, kMagic, kMagicSize) != 0) {
    ::close(impl_->fd);
    impl_->fd = -1;
    throw McapError("mcap: " + path + " is not an MCAP file (no MCAP magic at byte 0)");
  }
  impl_->pos = kMagicSize;
  impl_->summary.bytes_read = kMagicSize;
}

Reader::~Reader() {
  if (impl_->fd >= 0) ::close(impl_->fd);
}

std::optional<Message> Reader::next() {
  Impl& r = *impl_;
  Message m;
  while (!r.done || r.in_chunk) {
    if (r.in_chunk) {
      if (r.next_in_chunk(m)) return m;
      if (r.done) break;
      continue;
    }
    if (r.step(m)) return m;
  }
  return std::nullopt;
}

const FileSummary& Reader::read_all() {
  while (next().has_value()) {
  }
  return impl_->summary;
}

const FileSummary& Reader::summary() const { return impl_->summary; }

std::optional<std::string> Reader::attachment(const std::string& name) const {
  auto it = impl_->attachments.find(name);
  if (it == impl_->attachments.end()) return std::nullopt;
  return it->second;
}

}  // namespace skyarm::mcap

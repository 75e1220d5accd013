#pragma once
/// @file
/// Internals shared by the MCAP writer and reader (not part of the public API, but usable by
/// tools and tests): the binary format's constants (https://mcap.dev/spec), little-endian
/// encoding helpers, a bounds-checked decoding cursor and CRC-32.
///
/// Format summary (all integers little-endian):
///   file    := magic [Header] data-records [DataEnd] [summary records] [SummaryOffset...]
///              Footer magic
///   magic   := 0x89 'M' 'C' 'A' 'P' '0' '\r' '\n'
///   record  := opcode:u8 length:u64 content[length]
///   String  := u32 byte length + UTF-8 bytes; Bytes := u32 (Schema) or u64 (Chunk records,
///              Attachment data) length + bytes; Map := u32 byte length + (key, value) pairs;
///   Array   := u32 byte length + elements.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace skyarm::mcap::format {

inline constexpr unsigned char kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
inline constexpr std::size_t kMagicSize = 8;
inline constexpr std::size_t kRecordPrefix = 9;  // opcode + u64 length

enum Opcode : std::uint8_t {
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

/// "chunk", "message", ... for error messages ("record 0x42" for unknown opcodes).
std::string opcode_name(std::uint8_t opcode);

/// CRC-32 (ISO-HDLC; zlib's crc32_z): crc32_update(0, data, n) is the CRC of data;
/// crc32_update(crc32_update(0, a), b) is the CRC of a followed by b.
std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size);

// ---- encoding (appends to a std::string buffer) ------------------------------------------
inline void put_u8(std::string& out, std::uint8_t v) { out.push_back(static_cast<char>(v)); }
inline void put_u16(std::string& out, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
inline void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
inline void put_u64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
inline void put_string(std::string& out, const std::string& s) {
  put_u32(out, static_cast<std::uint32_t>(s.size()));
  out.append(s);
}
/// Overwrites 8 bytes at `pos` (for record lengths known only after the content).
inline void patch_u64(std::string& out, std::size_t pos, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out[pos + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}
inline void patch_u32(std::string& out, std::size_t pos, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[pos + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}

/// Begins a record: writes opcode and a placeholder length; returns the position to pass to
/// end_record.
inline std::size_t begin_record(std::string& out, std::uint8_t opcode) {
  put_u8(out, opcode);
  std::size_t pos = out.size();
  put_u64(out, 0);
  return pos;
}
inline void end_record(std::string& out, std::size_t length_pos) {
  patch_u64(out, length_pos, out.size() - length_pos - 8);
}

inline std::uint64_t get_u64(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// ---- decoding ----------------------------------------------------------------------------
/// A bounds-checked view of a record's content. Every getter returns false (and leaves the
/// cursor failed, with `error` set) instead of reading past the end.
class Cursor {
 public:
  Cursor(const unsigned char* data, std::size_t size) : p_(data), n_(size) {}

  bool u8(std::uint8_t& v) { return fixed(&v, 1, "u8"); }
  bool u16(std::uint16_t& v) { return le(v, "u16"); }
  bool u32(std::uint32_t& v) { return le(v, "u32"); }
  bool u64(std::uint64_t& v) { return le(v, "u64"); }
  bool string(std::string& s, const char* what = "string") {
    std::uint32_t len = 0;
    if (!u32(len)) return false;
    return bytes(s, len, what);
  }
  /// `len` raw bytes.
  bool bytes(std::string& s, std::uint64_t len, const char* what) {
    if (len > remaining()) return fail(what, len);
    s.assign(reinterpret_cast<const char*>(p_ + pos_), static_cast<std::size_t>(len));
    pos_ += static_cast<std::size_t>(len);
    return true;
  }
  /// A sub-cursor over the next `len` bytes (for maps and arrays).
  bool sub(Cursor& c, std::uint64_t len, const char* what) {
    if (len > remaining()) return fail(what, len);
    c = Cursor(p_ + pos_, static_cast<std::size_t>(len));
    pos_ += static_cast<std::size_t>(len);
    return true;
  }
  bool skip(std::uint64_t len, const char* what) {
    if (len > remaining()) return fail(what, len);
    pos_ += static_cast<std::size_t>(len);
    return true;
  }
  std::size_t remaining() const { return n_ - pos_; }
  std::size_t position() const { return pos_; }
  const unsigned char* here() const { return p_ + pos_; }
  const std::string& error() const { return error_; }

 private:
  template <typename T>
  bool le(T& v, const char* what) {
    unsigned char b[sizeof(T)] = {};
    if (!fixed(b, sizeof(T), what)) return false;
    T r = 0;
    for (int i = static_cast<int>(sizeof(T)) - 1; i >= 0; --i) r = static_cast<T>((r << 8) | b[i]);
    v = r;
    return true;
  }
  bool fixed(void* dst, std::size_t len, const char* what) {
    if (len > remaining()) return fail(what, len);
    std::memcpy(dst, p_ + pos_, len);
    pos_ += len;
    return true;
  }
  bool fail(const char* what, std::uint64_t needed) {
    error_ = std::string(what) + " at content byte " + std::to_string(pos_) + " needs " +
             std::to_string(needed) + " bytes, " + std::to_string(remaining()) + " left";
    return false;
  }

  const unsigned char* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
  std::string error_;
};

}  // namespace skyarm::mcap::format

/// @file
/// CRC-32 (slicing-by-4 table, reflected polynomial 0xEDB88320, as zlib) and opcode names.
#include "common/mcap/format.h"

#include <array>

namespace skyarm::mcap::format {
namespace {

struct CrcTables {
  std::array<std::array<std::uint32_t, 256>, 4> t{};
  CrcTables() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
      t[0][i] = c;
    }
    for (std::uint32_t i = 0; i < 256; ++i) {
      for (int s = 1; s < 4; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFF];
    }
  }
};

const CrcTables& tables() {
  static const CrcTables tabs;
  return tabs;
}

}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size) {
  const auto& t = tables().t;
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint32_t c = ~crc;
  while (size >= 4) {
    c ^= static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
    c = t[3][c & 0xFF] ^ t[2][(c >> 8) & 0xFF] ^ t[1][(c >> 16) & 0xFF] ^ t[0][c >> 24];
    p += 4;
    size -= 4;
  }
  while (size--) c = t[0][(c ^ *p++) & 0xFF] ^ (c >> 8);
  return ~c;
}

std::string opcode_name(std::uint8_t opcode) {
  switch (opcode) {
    case kHeader: return "header";
    case kFooter: return "footer";
    case kSchema: return "schema";
    case kChannel: return "channel";
    case kMessage: return "message";
    case kChunk: return "chunk";
    case kMessageIndex: return "message index";
    case kChunkIndex: return "chunk index";
    case kAttachment: return "attachment";
    case kAttachmentIndex: return "attachment index";
    case kStatistics: return "statistics";
    case kMetadata: return "metadata";
    case kMetadataIndex: return "metadata index";
    case kSummaryOffset: return "summary offset";
    case kDataEnd: return "data end";
    default: {
      static const char* hex = "0123456789abcdef";
      std::string s = "record 0x";
      s.push_back(hex[opcode >> 4]);
      s.push_back(hex[opcode & 15]);
      return s;
    }
  }
}

}  // namespace skyarm::mcap::format

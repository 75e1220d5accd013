/// @file
/// CRC-32 (zlib's) and opcode names.
#include "common/mcap/format.h"

#include <zlib.h>

namespace skyarm::mcap::format {

std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size) {
  return static_cast<std::uint32_t>(::crc32_z(crc, static_cast<const Bytef*>(data), size));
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

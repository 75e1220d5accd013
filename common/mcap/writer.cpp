/// @file
/// The MCAP writer (see mcap.h). Layout of a file it writes:
///
///   magic Header
///   ( Chunk MessageIndex* | Metadata | Attachment )*     <- the data section
///   DataEnd(crc of everything before it)
///   Schema* Channel* Statistics ChunkIndex* AttachmentIndex* MetadataIndex*  <- summary
///   SummaryOffset*                                       <- one per summary group
///   Footer(summary_start, summary_offset_start, summary crc) magic
///
/// Schema and channel records go into the chunk open when they are added (so a file cut
/// short still defines every channel whose chunk was closed) and are repeated in the summary.
/// Metadata and attachment records are written outside chunks right away (the spec forbids
/// them inside chunks). Every write to the file goes through write_all() on a plain file
/// descriptor (no stdio buffering, so nothing is held in a user-space buffer: the "fflush"
/// of the brief is implicit) followed by fdatasync() when a chunk, metadata or attachment is
/// complete. Any OS error fails the writer with McapError("<path>: <strerror>").

#include <fcntl.h>
#include <unistd.h>
#include <zstd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <iostream>
#include <limits>

#include "common/mcap/format.h"
#include "common/mcap/mcap.h"

namespace skyarm::mcap {

using namespace format;

namespace {

struct ChunkIndexEntry {
  std::uint64_t start_time = 0, end_time = 0;
  std::uint64_t chunk_start = 0, chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> index_offsets;
  std::uint64_t index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};

struct AttachmentIndexEntry {
  std::uint64_t offset = 0, length = 0, log_time = 0, create_time = 0, data_size = 0;
  std::string name, media_type;
};

struct MetadataIndexEntry {
  std::uint64_t offset = 0, length = 0;
  std::string name;
};

void encode_schema(std::string& out, const Schema& s) {
  auto pos = begin_record(out, kSchema);
  put_u16(out, s.id);
  put_string(out, s.name);
  put_string(out, s.encoding);
  put_string(out, s.data);  // Bytes with a u32 length prefix: same layout as a String
  end_record(out, pos);
}

void encode_channel(std::string& out, const Channel& c) {
  auto pos = begin_record(out, kChannel);
  put_u16(out, c.id);
  put_u16(out, c.schema_id);
  put_string(out, c.topic);
  put_string(out, c.message_encoding);
  std::string map;
  for (const auto& [k, v] : c.metadata) {
    put_string(map, k);
    put_string(map, v);
  }
  put_u32(out, static_cast<std::uint32_t>(map.size()));
  out += map;
  end_record(out, pos);
}

}  // namespace

struct Writer::Impl {
  std::string path;
  WriterOptions options;
  int fd = -1;
  bool failed = false;
  bool closed = false;
  std::uint64_t offset = 0;        // bytes written to the file so far
  std::uint32_t data_crc = 0;      // CRC of the data section (magic included), until DataEnd
  bool in_data_section = true;
  std::uint32_t summary_crc = 0;   // CRC from the summary start through the footer's fields
  bool in_summary = false;

  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  Statistics stats;
  std::vector<ChunkIndexEntry> chunk_indexes;
  std::vector<AttachmentIndexEntry> attachment_indexes;
  std::vector<MetadataIndexEntry> metadata_indexes;

  // The open chunk.
  std::string chunk;                   // uncompressed records
  bool chunk_open = false;
  std::chrono::steady_clock::time_point chunk_opened;
  std::uint64_t chunk_start_time = 0, chunk_end_time = 0;
  bool chunk_has_messages = false;
  std::uint64_t chunk_messages = 0;     // messages in the open chunk
  std::uint64_t messages_in_file = 0;   // messages of the chunks whose record is whole in the file
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index;
  ZSTD_CCtx* zctx = nullptr;

  [[noreturn]] void fail_os(const char* what, int err) {
    failed = true;
    throw McapError("mcap: " + std::string(what) + " " + path + ": " + std::strerror(err));
  }

  void check_usable() const {
    if (closed) throw McapError("mcap: " + path + ": writer already closed");
    if (failed) throw McapError("mcap: " + path + ": writer failed earlier (see the first error)");
  }

  void write_all(const std::string& bytes) {
    const char* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
      ssize_t n = ::write(fd, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        fail_os("writing", errno);
      }
      if (n == 0) fail_os("writing", EIO);
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    if (in_data_section) data_crc = crc32_update(data_crc, bytes.data(), bytes.size());
    if (in_summary) summary_crc = crc32_update(summary_crc, bytes.data(), bytes.size());
    offset += bytes.size();
  }

  void sync() {
    if (::fdatasync(fd) != 0 && errno != EINVAL && errno != EROFS) fail_os("syncing", errno);
  }

  void open_chunk_if_needed() {
    if (chunk_open) return;
    chunk.clear();
    chunk_index.clear();
    chunk_open = true;
    chunk_has_messages = false;
    chunk_messages = 0;
    chunk_start_time = chunk_end_time = 0;
    chunk_opened = std::chrono::steady_clock::now();
  }

  bool chunk_due() const {
    if (!chunk_open) return false;
    if (chunk.size() >= options.chunk_size) return true;
    if (options.flush_period > 0) {
      double age = std::chrono::duration<double>(std::chrono::steady_clock::now() - chunk_opened).count();
      if (age >= options.flush_period) return true;
    }
    return false;
  }

  void close_chunk() {
    if (!chunk_open) return;
    chunk_open = false;
    if (chunk.empty()) return;
    ChunkIndexEntry idx;
    idx.start_time = chunk_start_time;
    idx.end_time = chunk_end_time;
    idx.uncompressed_size = chunk.size();
    const std::uint32_t crc = crc32_update(0, chunk.data(), chunk.size());
    std::string compressed;
    const std::string* payload_ptr = &chunk;  // compression "": the records as they are
    if (options.compression == Compression::kZstd) {
      idx.compression = "zstd";
      if (zctx == nullptr) zctx = ZSTD_createCCtx();
      if (zctx == nullptr) {
        failed = true;
        throw McapError("mcap: " + path + ": cannot allocate a zstd context");
      }
      compressed.resize(ZSTD_compressBound(chunk.size()));
      std::size_t n = ZSTD_compressCCtx(zctx, compressed.data(), compressed.size(), chunk.data(), chunk.size(),
                                        options.compression_level);
      if (ZSTD_isError(n)) {
        failed = true;
        throw McapError("mcap: " + path + ": zstd compression failed: " + ZSTD_getErrorName(n));
      }
      compressed.resize(n);
      payload_ptr = &compressed;
    }
    const std::string& payload = *payload_ptr;
    idx.compressed_size = payload.size();

    std::string rec;
    rec.reserve(payload.size() + 64 + chunk_index.size() * 32);
    auto pos = begin_record(rec, kChunk);
    put_u64(rec, chunk_start_time);
    put_u64(rec, chunk_end_time);
    put_u64(rec, chunk.size());
    put_u32(rec, crc);
    put_string(rec, idx.compression);
    put_u64(rec, payload.size());
    rec += payload;
    end_record(rec, pos);
    idx.chunk_start = offset;
    idx.chunk_length = rec.size();

    // Message index records, one per channel with messages in this chunk, in channel order.
    std::string indexes;
    for (const auto& [channel_id, entries] : chunk_index) {
      idx.index_offsets[channel_id] = offset + rec.size() + indexes.size();
      auto ipos = begin_record(indexes, kMessageIndex);
      put_u16(indexes, channel_id);
      put_u32(indexes, static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [log_time, off] : entries) {
        put_u64(indexes, log_time);
        put_u64(indexes, off);
      }
      end_record(indexes, ipos);
    }
    idx.index_length = indexes.size();
    // The chunk record first: once it is whole in the file its messages are readable (a reader
    // needs no message index), whatever happens to the writes after it.
    write_all(rec);
    messages_in_file += chunk_messages;
    write_all(indexes);
    sync();
    chunk_indexes.push_back(std::move(idx));
    stats.chunk_count += 1;
    chunk.clear();
    chunk_index.clear();
  }

  void write_summary_and_footer() {
    close_chunk();
    // DataEnd: CRC of everything before it.
    std::string rec;
    auto pos = begin_record(rec, kDataEnd);
    put_u32(rec, data_crc);
    end_record(rec, pos);
    write_all(rec);
    in_data_section = false;

    const std::uint64_t summary_start = offset;
    in_summary = true;
    struct Group {
      std::uint8_t opcode;
      std::uint64_t start, length;
    };
    std::vector<Group> groups;
    auto group = [&](std::uint8_t opcode, const std::string& bytes) {
      if (bytes.empty()) return;
      groups.push_back({opcode, offset, bytes.size()});
      write_all(bytes);
    };

    std::string g;
    for (const auto& [id, s] : schemas) encode_schema(g, s);
    group(kSchema, g);
    g.clear();
    for (const auto& [id, c] : channels) encode_channel(g, c);
    group(kChannel, g);
    g.clear();
    pos = begin_record(g, kStatistics);
    put_u64(g, stats.message_count);
    put_u16(g, static_cast<std::uint16_t>(schemas.size()));
    put_u32(g, static_cast<std::uint32_t>(channels.size()));
    put_u32(g, stats.attachment_count);
    put_u32(g, stats.metadata_count);
    put_u32(g, stats.chunk_count);
    put_u64(g, stats.message_start_time);
    put_u64(g, stats.message_end_time);
    put_u32(g, static_cast<std::uint32_t>(stats.channel_message_counts.size() * 10));
    for (const auto& [id, n] : stats.channel_message_counts) {
      put_u16(g, id);
      put_u64(g, n);
    }
    end_record(g, pos);
    group(kStatistics, g);
    g.clear();
    for (const auto& c : chunk_indexes) {
      pos = begin_record(g, kChunkIndex);
      put_u64(g, c.start_time);
      put_u64(g, c.end_time);
      put_u64(g, c.chunk_start);
      put_u64(g, c.chunk_length);
      put_u32(g, static_cast<std::uint32_t>(c.index_offsets.size() * 10));
      for (const auto& [id, off] : c.index_offsets) {
        put_u16(g, id);
        put_u64(g, off);
      }
      put_u64(g, c.index_length);
      put_string(g, c.compression);
      put_u64(g, c.compressed_size);
      put_u64(g, c.uncompressed_size);
      end_record(g, pos);
    }
    group(kChunkIndex, g);
    g.clear();
    for (const auto& a : attachment_indexes) {
      pos = begin_record(g, kAttachmentIndex);
      put_u64(g, a.offset);
      put_u64(g, a.length);
      put_u64(g, a.log_time);
      put_u64(g, a.create_time);
      put_u64(g, a.data_size);
      put_string(g, a.name);
      put_string(g, a.media_type);
      end_record(g, pos);
    }
    group(kAttachmentIndex, g);
    g.clear();
    for (const auto& m : metadata_indexes) {
      pos = begin_record(g, kMetadataIndex);
      put_u64(g, m.offset);
      put_u64(g, m.length);
      put_string(g, m.name);
      end_record(g, pos);
    }
    group(kMetadataIndex, g);
    g.clear();

    const std::uint64_t summary_offset_start = offset;
    for (const auto& gr : groups) {
      pos = begin_record(g, kSummaryOffset);
      put_u8(g, gr.opcode);
      put_u64(g, gr.start);
      put_u64(g, gr.length);
      end_record(g, pos);
    }
    write_all(g);
    g.clear();

    // Footer: the summary CRC covers the summary start through summary_offset_start (the
    // footer's opcode, length and first two fields included).
    put_u8(g, kFooter);
    put_u64(g, 20);
    put_u64(g, summary_start);
    put_u64(g, summary_offset_start);
    const std::uint32_t crc = crc32_update(summary_crc, g.data(), g.size());
    put_u32(g, crc);
    in_summary = false;
    write_all(g);
    write_all(std::string(reinterpret_cast<const char*>(kMagic), kMagicSize));
    sync();
  }
};

Writer::Writer(const std::string& path, const WriterOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->options = options;
  if (options.chunk_size == 0) impl_->options.chunk_size = 1;
  impl_->fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (impl_->fd < 0) {
    int err = errno;
    throw McapError("mcap: cannot create " + path + ": " + std::strerror(err));
  }
  try {
    std::string rec(reinterpret_cast<const char*>(kMagic), kMagicSize);
    auto pos = begin_record(rec, kHeader);
    put_string(rec, options.profile);
    put_string(rec, options.library);
    end_record(rec, pos);
    impl_->write_all(rec);
    impl_->sync();
  } catch (...) {
    ::close(impl_->fd);
    impl_->fd = -1;
    throw;
  }
}

Writer::~Writer() {
  try {
    if (!impl_->closed && !impl_->failed) close();
  } catch (const std::exception& e) {
    std::cerr << "mcap: closing " << impl_->path << " failed: " << e.what() << "\n";
  }
  if (impl_->fd >= 0) ::close(impl_->fd);
  if (impl_->zctx != nullptr) ZSTD_freeCCtx(impl_->zctx);
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  impl_->check_usable();
  if (impl_->schemas.size() >= 0xFFFF) throw McapError("mcap: " + impl_->path + ": too many schemas");
  Schema s;
  s.id = static_cast<std::uint16_t>(impl_->schemas.size() + 1);
  s.name = name;
  s.encoding = encoding;
  s.data = data;
  impl_->open_chunk_if_needed();
  encode_schema(impl_->chunk, s);
  impl_->schemas[s.id] = s;
  impl_->stats.schema_count = static_cast<std::uint16_t>(impl_->schemas.size());
  return s.id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  impl_->check_usable();
  if (schema_id != 0 && impl_->schemas.count(schema_id) == 0) {
    throw McapError("mcap: " + impl_->path + ": add_channel(" + topic + "): unknown schema id " +
                    std::to_string(schema_id));
  }
  if (impl_->channels.size() >= 0xFFFF) throw McapError("mcap: " + impl_->path + ": too many channels");
  Channel c;
  c.id = static_cast<std::uint16_t>(impl_->channels.size() + 1);
  c.schema_id = schema_id;
  c.topic = topic;
  c.message_encoding = message_encoding;
  c.metadata = metadata;
  impl_->open_chunk_if_needed();
  encode_channel(impl_->chunk, c);
  impl_->channels[c.id] = c;
  impl_->stats.channel_count = static_cast<std::uint32_t>(impl_->channels.size());
  return c.id;
}

void Writer::write(const Message& m) {
  impl_->check_usable();
  if (impl_->channels.count(m.channel_id) == 0) {
    throw McapError("mcap: " + impl_->path + ": write(): unknown channel id " + std::to_string(m.channel_id));
  }
  Impl& w = *impl_;
  w.open_chunk_if_needed();
  const std::uint64_t off = w.chunk.size();
  auto pos = begin_record(w.chunk, kMessage);
  put_u16(w.chunk, m.channel_id);
  put_u32(w.chunk, m.sequence);
  put_u64(w.chunk, m.log_time);
  put_u64(w.chunk, m.publish_time);
  w.chunk += m.data;
  end_record(w.chunk, pos);
  w.chunk_index[m.channel_id].emplace_back(m.log_time, off);
  ++w.chunk_messages;
  if (!w.chunk_has_messages) {
    w.chunk_start_time = w.chunk_end_time = m.log_time;
    w.chunk_has_messages = true;
  } else {
    if (m.log_time < w.chunk_start_time) w.chunk_start_time = m.log_time;
    if (m.log_time > w.chunk_end_time) w.chunk_end_time = m.log_time;
  }
  Statistics& s = w.stats;
  if (s.message_count == 0) {
    s.message_start_time = s.message_end_time = m.log_time;
  } else {
    if (m.log_time < s.message_start_time) s.message_start_time = m.log_time;
    if (m.log_time > s.message_end_time) s.message_end_time = m.log_time;
  }
  s.message_count += 1;
  s.channel_message_counts[m.channel_id] += 1;
  if (w.chunk_due()) w.close_chunk();
}

void Writer::add_metadata(const std::string& name, const std::map<std::string, std::string>& entries) {
  impl_->check_usable();
  std::string rec;
  auto pos = begin_record(rec, kMetadata);
  put_string(rec, name);
  std::string map;
  for (const auto& [k, v] : entries) {
    put_string(map, k);
    put_string(map, v);
  }
  put_u32(rec, static_cast<std::uint32_t>(map.size()));
  rec += map;
  end_record(rec, pos);
  MetadataIndexEntry idx{impl_->offset, rec.size(), name};
  impl_->write_all(rec);
  impl_->sync();
  impl_->metadata_indexes.push_back(idx);
  impl_->stats.metadata_count += 1;
}

void Writer::add_attachment(const std::string& name, const std::string& media_type, const std::string& data,
                            std::uint64_t log_time, std::uint64_t create_time) {
  impl_->check_usable();
  std::string rec;
  auto pos = begin_record(rec, kAttachment);
  const std::size_t content = rec.size();
  put_u64(rec, log_time);
  put_u64(rec, create_time);
  put_string(rec, name);
  put_string(rec, media_type);
  put_u64(rec, data.size());
  rec += data;
  put_u32(rec, crc32_update(0, rec.data() + content, rec.size() - content));
  end_record(rec, pos);
  AttachmentIndexEntry idx{impl_->offset, rec.size(), log_time, create_time, data.size(), name, media_type};
  impl_->write_all(rec);
  impl_->sync();
  impl_->attachment_indexes.push_back(idx);
  impl_->stats.attachment_count += 1;
}

void Writer::flush_if_due() {
  impl_->check_usable();
  if (impl_->chunk_due()) impl_->close_chunk();
}

void Writer::close() {
  if (impl_->closed) return;
  if (impl_->failed) throw McapError("mcap: " + impl_->path + ": writer failed earlier; cannot close cleanly");
  impl_->write_summary_and_footer();
  impl_->closed = true;
  if (::close(impl_->fd) != 0) {
    int err = errno;
    impl_->fd = -1;
    throw McapError("mcap: closing " + impl_->path + ": " + std::strerror(err));
  }
  impl_->fd = -1;
}

const Statistics& Writer::statistics() const { return impl_->stats; }
const std::string& Writer::path() const { return impl_->path; }
std::uint64_t Writer::messages_in_file() const { return impl_->messages_in_file; }

}  // namespace skyarm::mcap

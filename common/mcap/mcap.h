#pragma once
/// @file
/// MCAP (https://mcap.dev/spec, version 0 of the binary format) written and read by SkyArm's
/// own code: no C++ MCAP library is packaged in Debian. No Fast DDS, no spdlog: the recorder
/// (components/logger) and the tools (`skyarm record ...`) sit on top of this.
///
/// Writer: header; schema and channel records (repeated inside the chunk that first uses
/// them, as the spec requires for chunk-local readers); messages in chunks (optionally zstd
/// compressed) each followed by its message index records; at close a data end record, a
/// summary section (schemas, channels, chunk indexes, statistics, metadata and attachment
/// indexes), summary offsets and the footer, then the closing magic. Chunks are closed and
/// flushed (fflush + fdatasync) when they reach `chunk_size` bytes or `flush_period` of wall
/// time, so a SIGKILLed writer leaves every closed chunk readable.
/// (Implementation note: the writer uses write(2) on a plain file descriptor, so no user-space
/// buffer holds closed data and "fflush" is implicit; fdatasync follows every closed chunk,
/// metadata and attachment record. Files: common/mcap/writer.cpp, reader.cpp, format.h.)
///
/// Reader: reads a file front to back (it does not need the summary: a file without one, e.g.
/// from a killed recorder, is read up to its last complete record) and reports where and why
/// it stopped if the file is truncated or corrupt. Never crashes on foreign or malformed input:
/// every length is bounds-checked against the file size before use.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace skyarm::mcap {

/// Anything wrong with a file being read (names the file, the byte offset and the problem),
/// or a failure to write (names the file and the OS error). Tools map it to exit code 2 when
/// the input is bad, 1 when writing failed.
class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Compression { kNone, kZstd };

struct Schema {
  std::uint16_t id = 0;      ///< > 0
  std::string name;          ///< e.g. "skyarm/msg/PlantState"
  std::string encoding;      ///< e.g. "ros2msg" or "omgidl"
  std::string data;          ///< the schema text
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;               ///< the DDS topic name, e.g. "skyarm/plant/state"
  std::string message_encoding;    ///< "cdr"
  std::map<std::string, std::string> metadata;  ///< e.g. {"qos_profile": "periodic_reader"}
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;      ///< ns since 1970: when the recorder received it
  std::uint64_t publish_time = 0;  ///< ns since 1970: the writer's source timestamp
  std::string data;                ///< the serialized payload, bytes exactly as received
};

struct WriterOptions {
  std::string profile = "skyarm";      ///< header.profile
  std::string library = "skyarm";      ///< header.library
  Compression compression = Compression::kNone;
  std::uint64_t chunk_size = 1 << 20;  ///< bytes of uncompressed records per chunk (soft)
  double flush_period = 0.5;           ///< s of wall time: a chunk older than this is closed
                                       ///< (<= 0: no time-based closing)
  int compression_level = 3;           ///< zstd level (1 fast .. 19 small)
};

/// Counts, per channel and in all, for `info` and for the recorder's own accounting.
struct Statistics {
  std::uint64_t message_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint32_t chunk_count = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
  // The Statistics record's remaining fields (MCAP spec), so `skyarm info` can print them:
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
};

class Writer {
 public:
  /// Creates (truncates) `path` and writes the header. Throws McapError (path not writable).
  Writer(const std::string& path, const WriterOptions& options = {});
  /// Closes the file cleanly (close()) unless already closed; never throws (logs to stderr).
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Registers a schema / channel (ids assigned by the writer, returned). Throws McapError
  /// on an unknown schema id.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// Appends a message to the open chunk; closes and flushes the chunk when it is full or older
  /// than flush_period. Throws McapError on a write failure (disk full: ENOSPC), after which
  /// the writer is failed: everything flushed before stays readable.
  void write(const Message& message);
  /// Metadata record (name + key/value map): the run's configuration, e.g. "skyarm.run".
  void add_metadata(const std::string& name, const std::map<std::string, std::string>& entries);
  /// Attachment record (a whole file, e.g. the scenario YAML or the QoS profiles XML).
  void add_attachment(const std::string& name, const std::string& media_type, const std::string& data,
                      std::uint64_t log_time, std::uint64_t create_time);
  /// Closes the open chunk if it is older than flush_period (call it from a periodic timer so
  /// an idle recorder still flushes). Throws McapError like write().
  void flush_if_due();
  /// Closes the open chunk, writes data end, summary, summary offsets, footer, magic; closes
  /// the file. Idempotent. Throws McapError on a write failure.
  void close();

  /// Every message written (accepted), open chunk included.
  const Statistics& statistics() const;
  const std::string& path() const;
  /// The messages of the chunks whose chunk record is whole in the file: what a reader gets
  /// even if the writer failed (disk full) afterwards. After close(), statistics().message_count.
  std::uint64_t messages_in_file() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What a front-to-back read found.
struct FileSummary {
  std::string profile, library;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  Statistics statistics;           ///< counted while reading (not copied from the summary)
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
  std::vector<std::string> attachment_names;
  bool closed_cleanly = false;     ///< footer and closing magic present and consistent
  /// Empty if the whole file was read; else where and why reading stopped, e.g.
  /// "truncated at byte 123456 inside a chunk record (needs 70000 bytes, 512 left)".
  std::string stopped;
  std::uint64_t bytes_read = 0;    ///< offset of the first byte not accepted
  // For diagnostics of a damaged or partial file:
  std::uint64_t file_size = 0;
  /// The summary section's Statistics record, if the file has one (closed files do).
  std::optional<Statistics> recorded_statistics;
  /// Compression of the chunks met ("" or "zstd"; several if mixed).
  std::vector<std::string> compressions;
};

class Reader {
 public:
  /// Opens `path` and checks the magic. Throws McapError (missing file, not an MCAP file).
  explicit Reader(const std::string& path);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Next message in file order (chunks decompressed as they come), or nullopt at the end of
  /// the readable data (see summary().stopped for why it ended early). Schemas, channels,
  /// metadata and attachments met on the way are added to summary().
  std::optional<Message> next();
  /// Reads everything that is left (counting, without keeping messages) and returns the
  /// summary. Cheap to call again.
  const FileSummary& read_all();
  /// What has been read so far.
  const FileSummary& summary() const;
  /// The attachment's bytes, if one of that name has been read.
  std::optional<std::string> attachment(const std::string& name) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyarm::mcap

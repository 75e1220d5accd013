/// @file
/// mcap_interop_fixture OUT.mcap [--zstd] [--count N] [--seed S] [--no-close]
///
/// Writes an MCAP file with skyarm::mcap::Writer holding N real serialized samples (fastddsgen
/// PubSubType, CDR with encapsulation header) of every SkyArm type, every field set by the
/// generated fillers (tools/mcap/fill.h), interleaved in log-time order, each type on topic
/// "skyarm/fixture/<Type>" with its generated ros2msg schema; also a foreign channel
/// (std_msgs/msg/String, not exported), a channel without messages, a metadata record and an
/// attachment. Small chunks (8 KiB) so there are many. --no-close: exit without closing, as a
/// killed recorder would (every closed chunk stays readable). The interop test reads the file
/// with an independent reader and compares with `skyarm export`.

#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <string>

#include "common/mcap/mcap.h"
#include "common/mcap/schemas.h"
#include "tools/mcap/fill.h"

int main(int argc, char** argv) {
  namespace m = skyarm::mcap;
  std::string out;
  bool zstd = false, close = true;
  std::uint64_t count = 40, seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--zstd") {
      zstd = true;
    } else if (a == "--no-close") {
      close = false;
    } else if ((a == "--count" || a == "--seed") && i + 1 < argc) {
      (a == "--count" ? count : seed) = std::strtoull(argv[++i], nullptr, 10);
    } else if (out.empty() && a.rfind("--", 0) != 0) {
      out = a;
    } else {
      std::cerr << "usage: mcap_interop_fixture OUT.mcap [--zstd] [--count N] [--seed S] [--no-close]\n";
      return 2;
    }
  }
  if (out.empty()) {
    std::cerr << "usage: mcap_interop_fixture OUT.mcap [--zstd] [--count N] [--seed S] [--no-close]\n";
    return 2;
  }
  try {
    m::WriterOptions opt;
    opt.compression = zstd ? m::Compression::kZstd : m::Compression::kNone;
    opt.chunk_size = 8192;
    opt.library = "skyarm mcap_interop_fixture";
    auto* writer = new m::Writer(out, opt);  // not deleted with --no-close (no footer written)
    struct Entry {
      const skyarm::mcap::tools::FilledType* type;
      std::uint16_t channel;
    };
    std::vector<Entry> entries;
    for (const auto& t : skyarm::mcap::tools::filled_types()) {
      const auto& s = m::schema_for(t.schema_name);
      const auto schema_id = writer->add_schema(s.name, s.encoding, s.data);
      const std::string bare = s.name.substr(s.name.rfind('/') + 1);
      entries.push_back({&t, writer->add_channel(schema_id, "skyarm/fixture/" + bare, "cdr", {{"fixture", "1"}})});
    }
    const auto foreign_schema = writer->add_schema("std_msgs/msg/String", "ros2msg", "string data\n");
    const auto foreign = writer->add_channel(foreign_schema, "chatter", "cdr");
    writer->add_channel(1, "skyarm/fixture/silent", "cdr");  // defined, never written
    writer->add_metadata("skyarm.fixture", {{"seed", std::to_string(seed)}, {"count", std::to_string(count)}});
    writer->add_attachment("fixture.txt", "text/plain", "made by mcap_interop_fixture\n", 1, 2);

    skyarm::mcap::tools::Filler filler(seed);
    std::uint64_t t = 1'765'800'000'000'000'000ull;
    std::uint32_t seq = 0;
    for (std::uint64_t k = 0; k < count; ++k) {
      for (const auto& e : entries) {
        m::Message msg;
        msg.channel_id = e.channel;
        msg.sequence = seq++;
        msg.log_time = t;
        msg.publish_time = t - 12345;
        msg.data = e.type->make_payload(filler);
        if (msg.data.empty()) {
          std::cerr << "mcap_interop_fixture: serializing " << e.type->schema_name << " failed\n";
          return 1;
        }
        writer->write(msg);
        t += 1'000'000;
      }
      m::Message msg;
      msg.channel_id = foreign;
      msg.sequence = seq++;
      msg.log_time = msg.publish_time = t;
      // CDR LE encapsulation, string "hi": u32 length 3 (with NUL), 'h' 'i' '\0'.
      msg.data = std::string("\x00\x01\x00\x00\x03\x00\x00\x00hi\x00", 11);
      writer->write(msg);
    }
    if (close) {
      writer->close();
      delete writer;
    }
    std::cout << out << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mcap_interop_fixture: " << e.what() << "\n";
    return 1;
  }
}

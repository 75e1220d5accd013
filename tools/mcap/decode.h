#pragma once
/// @file
/// Decoding SkyArm CDR payloads into flat fields, for `skyarm export` (Fast DDS builds only).
/// The per-type visitors are generated from idl/skyarm.idl by tools/mcap/idl_to_ros2msg.py
/// (--export-cpp), so a field added to the IDL appears in the CSV without an edit here. The
/// payload is deserialized by the fastddsgen PubSubType (the same code the components use),
/// from the bytes exactly as recorded (4-byte CDR encapsulation header first).

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace skyarm::mcap::tools {

/// One value, already formatted for a CSV cell: integers in decimal, doubles with 17
/// significant digits (round-trip exact; "nan", "inf", "-inf"), booleans 1/0, strings as they are
/// (the CSV writer quotes them).
struct Cell {
  std::string text;
  bool is_string = false;

  static Cell uint(std::uint64_t v) { return {std::to_string(v), false}; }
  static Cell int_(std::int64_t v) { return {std::to_string(v), false}; }
  static Cell float_(double v) {
    if (std::isnan(v)) return {"nan", false};
    if (std::isinf(v)) return {v > 0 ? "inf" : "-inf", false};
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return {buf, false};
  }
  static Cell bool_(bool v) { return {v ? "1" : "0", false}; }
  static Cell string(const std::string& v) { return {v, true}; }
};

/// Receives a decoded message's fields in IDL order; nested struct fields are named
/// "header.seq", sequences arrive whole (the exporter spreads them over name_0 .. name_(n-1)).
class FieldSink {
 public:
  virtual ~FieldSink() = default;
  virtual void field(const std::string& name, Cell cell) = 0;
  virtual void sequence(const std::string& name, const std::vector<Cell>& cells) = 0;

  // The generated visitors call these.
  void uint(const std::string& n, std::uint64_t v) { field(n, Cell::uint(v)); }
  void int_(const std::string& n, std::int64_t v) { field(n, Cell::int_(v)); }
  void float_(const std::string& n, double v) { field(n, Cell::float_(v)); }
  void bool_(const std::string& n, bool v) { field(n, Cell::bool_(v)); }
  void string(const std::string& n, const std::string& v) { field(n, Cell::string(v)); }
};

struct Decoder {
  std::string schema_name;  ///< "skyarm/msg/PlantState"
  std::string dds_name;     ///< "skyarm::msg::PlantState"
  /// Deserializes `payload` and reports its fields; false if the bytes are not a valid sample.
  std::function<bool(const std::string& payload, FieldSink& sink)> decode;
};

/// Every SkyArm type (generated).
const std::vector<Decoder>& decoders();

/// The decoder for an MCAP schema name or DDS type name; nullptr if none.
inline const Decoder* find_decoder(const std::string& name) {
  for (const auto& d : decoders()) {
    if (d.schema_name == name || d.dds_name == name) return &d;
  }
  return nullptr;
}

}  // namespace skyarm::mcap::tools

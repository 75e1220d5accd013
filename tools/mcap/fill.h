#pragma once
/// @file
/// Deterministic sample generation for test fixtures (library skyarm_mcap_fill, Fast DDS
/// builds): every SkyArm type filled field by field (fillers generated from idl/skyarm.idl by
/// tools/mcap/idl_to_ros2msg.py --fill-cpp) and serialized by its fastddsgen PubSubType, so
/// the payloads are exactly what a DDS writer sends. Values cover edge cases: integer extremes,
/// doubles of every magnitude (and -0.0), empty and full bounded sequences, strings with CSV
/// metacharacters (comma, double quote, newline) up to their bound.

#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

namespace skyarm::mcap::tools {

class Filler {
 public:
  explicit Filler(std::uint64_t seed) : rng_(seed) {}

  template <typename T>
  T value() {
    if constexpr (std::is_same_v<T, bool>) {
      return (rng_() & 1) != 0;
    } else if constexpr (std::is_floating_point_v<T>) {
      switch (rng_() % 8) {
        case 0: return static_cast<T>(0.0);
        case 1: return static_cast<T>(-0.0);
        case 2: return static_cast<T>(std::uniform_real_distribution<double>(-1e300, 1e300)(rng_));
        case 3: return static_cast<T>(std::uniform_real_distribution<double>(-1e-300, 1e-300)(rng_));
        case 4: return std::numeric_limits<T>::denorm_min();
        default: return static_cast<T>(std::normal_distribution<double>(0.0, 10.0)(rng_));
      }
    } else {
      switch (rng_() % 6) {
        case 0: return std::numeric_limits<T>::max();
        case 1: return std::numeric_limits<T>::min();
        case 2: return static_cast<T>(0);
        default: return static_cast<T>(rng_());
      }
    }
  }

  /// A length in [0, bound], often 0, 8 (SkyArm's coordinate count) or the bound.
  std::size_t length(std::size_t bound) {
    switch (rng_() % 6) {
      case 0: return 0;
      case 1: return bound;
      case 2: case 3: return bound >= 8 ? 8 : bound;
      default: return static_cast<std::size_t>(rng_() % (bound + 1));
    }
  }

  std::uint32_t enumerator(std::uint32_t count) { return static_cast<std::uint32_t>(rng_() % count); }

  /// Printable ASCII with CSV metacharacters, length in [0, bound].
  std::string text(std::size_t bound) {
    static const char alphabet[] = "abcXYZ019 _-/.,\"'\n;:=#";
    const std::size_t n = length(bound);
    std::string s;
    for (std::size_t i = 0; i < n; ++i) s.push_back(alphabet[rng_() % (sizeof alphabet - 1)]);
    return s;
  }

 private:
  std::mt19937_64 rng_;
};

struct FilledType {
  std::string schema_name;  ///< "skyarm/msg/PlantState"
  /// A new sample with every field set from the filler, serialized (CDR, encapsulation first).
  std::function<std::string(Filler&)> make_payload;
};

/// Every struct of idl/skyarm.idl (generated).
const std::vector<FilledType>& filled_types();

}  // namespace skyarm::mcap::tools

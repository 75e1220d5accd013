#include "common/netem/netem_config.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <set>
#include <sstream>

#include "common/config/yaml_reader.h"

namespace skyarm::netem {
namespace {

using std::chrono::nanoseconds;

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& problem) {
  throw NetemConfigError(source, key, problem);
}

std::string quoted(const std::string& value) { return "'" + value + "'"; }

/// Whole-string unsigned integer, decimal digits only.
bool parse_unsigned(const std::string& text, std::uint64_t& out) {
  if (text.empty() || text[0] == '+' || text[0] == '-') return false;
  const char* first = text.data();
  const char* last = first + text.size();
  auto [ptr, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && ptr == last;
}

/// Whole-string non-negative finite decimal (no sign, no exponent games beyond from_chars).
bool parse_fraction_number(const std::string& text, double& out) {
  if (text.empty() || text[0] == '+' || text[0] == '-') return false;
  const char* first = text.data();
  const char* last = first + text.size();
  auto [ptr, ec] = std::from_chars(first, last, out, std::chars_format::fixed);
  return ec == std::errc() && ptr == last && std::isfinite(out);
}

nanoseconds parse_duration(const std::string& source, const std::string& key, const std::string& value) {
  const std::string rule = "must be a non-negative number with a unit ns, us, ms or s (e.g. 5ms, 250us)";
  if (value[0] == '-') fail(source, key, "value " + quoted(value) + " is negative: " + rule);
  const std::size_t last_digit = value.find_last_not_of("abcdefghijklmnopqrstuvwxyz");
  const std::size_t unit_at = last_digit == std::string::npos ? 0 : last_digit + 1;
  const std::string number = value.substr(0, unit_at);
  const std::string unit = value.substr(unit_at);
  if (unit.empty()) fail(source, key, "value " + quoted(value) + " has no unit: " + rule);
  double scale = 0.0;
  if (unit == "ns") scale = 1.0;
  else if (unit == "us") scale = 1e3;
  else if (unit == "ms") scale = 1e6;
  else if (unit == "s") scale = 1e9;
  else fail(source, key, "value " + quoted(value) + " has unknown unit " + quoted(unit) + ": " + rule);
  double magnitude = 0.0;
  if (!parse_fraction_number(number, magnitude)) {
    fail(source, key, "value " + quoted(value) + " is not a number: " + rule);
  }
  const double ns = magnitude * scale;
  if (ns > static_cast<double>(kMaxDelay.count())) {
    fail(source, key, "value " + quoted(value) + " exceeds the 60 s maximum");
  }
  return nanoseconds(static_cast<std::int64_t>(std::llround(ns)));
}

double parse_loss(const std::string& source, const std::string& value) {
  const std::string rule = "must be a fraction in [0, 1] (e.g. 0.02) or a percentage in [0%, 100%] (e.g. 2%)";
  std::string number = value;
  double scale = 1.0;
  if (!number.empty() && number.back() == '%') {
    number.pop_back();
    scale = 0.01;
  }
  double loss = 0.0;
  if (!parse_fraction_number(number, loss)) fail(source, "loss", "value " + quoted(value) + " " + rule);
  loss *= scale;
  if (loss < 0.0 || loss > 1.0) fail(source, "loss", "value " + quoted(value) + " " + rule);
  return loss;
}

/// dotted quad, each octet 0..255, no leading '+', at most 3 digits.
bool parse_ipv4(const std::string& text, std::array<std::uint8_t, 4>& out) {
  std::size_t start = 0;
  for (int i = 0; i < 4; ++i) {
    std::size_t end = (i < 3) ? text.find('.', start) : text.size();
    if (end == std::string::npos) return false;
    const std::string part = text.substr(start, end - start);
    std::uint64_t octet = 0;
    if (part.empty() || part.size() > 3 || !parse_unsigned(part, octet) || octet > 255) return false;
    out[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(octet);
    start = end + 1;
  }
  return true;
}

DestinationFilter parse_destination(const std::string& source, const std::string& value) {
  const std::string rule =
      "must be <ipv4>[/<prefix bits>][:<port>], *:<port> or :<port> (e.g. 127.0.0.1:7411, 10.0.0.0/24)";
  DestinationFilter filter;
  std::string host = value;
  const std::size_t colon = value.rfind(':');
  if (colon != std::string::npos) {
    host = value.substr(0, colon);
    std::uint64_t port = 0;
    const std::string port_text = value.substr(colon + 1);
    if (!parse_unsigned(port_text, port) || port == 0 || port > 65535) {
      fail(source, "dst", "value " + quoted(value) + ": port " + quoted(port_text) +
                              " must be an integer in [1, 65535]; " + rule);
    }
    filter.port = static_cast<std::uint16_t>(port);
  }
  if (host.empty() || host == "*") {
    if (filter.port == 0) fail(source, "dst", "value " + quoted(value) + " selects nothing specific; " + rule);
    filter.prefix_length = 0;
    return filter;
  }
  std::string address = host;
  filter.prefix_length = 32;
  const std::size_t slash = host.find('/');
  if (slash != std::string::npos) {
    address = host.substr(0, slash);
    std::uint64_t bits = 0;
    const std::string bits_text = host.substr(slash + 1);
    if (!parse_unsigned(bits_text, bits) || bits < 1 || bits > 32) {
      fail(source, "dst", "value " + quoted(value) + ": prefix " + quoted(bits_text) +
                              " must be an integer in [1, 32]; " + rule);
    }
    filter.prefix_length = static_cast<int>(bits);
  }
  if (!parse_ipv4(address, filter.address)) {
    fail(source, "dst", "value " + quoted(value) + ": " + quoted(address) + " is not an IPv4 address; " + rule);
  }
  return filter;
}

std::size_t parse_count(const std::string& source, const std::string& key, const std::string& value) {
  std::uint64_t count = 0;
  if (!parse_unsigned(value, count) || count == 0) {
    fail(source, key, "value " + quoted(value) + " must be a positive integer");
  }
  return static_cast<std::size_t>(count);
}

std::string format_duration(nanoseconds d) {
  const auto ns = d.count();
  std::ostringstream out;
  if (ns == 0) out << "0ms";
  else if (ns % 1000000000 == 0) out << ns / 1000000000 << "s";
  else if (ns % 1000000 == 0) out << ns / 1000000 << "ms";
  else if (ns % 1000 == 0) out << ns / 1000 << "us";
  else out << ns << "ns";
  return out.str();
}

}  // namespace

bool DestinationFilter::matches(const std::array<std::uint8_t, 4>& ipv4, std::uint32_t udp_port) const {
  if (port != 0 && udp_port != port) return false;
  int remaining = prefix_length;
  for (std::size_t i = 0; i < 4 && remaining > 0; ++i, remaining -= 8) {
    const int bits = remaining >= 8 ? 8 : remaining;
    const std::uint8_t mask = static_cast<std::uint8_t>(0xFFu << (8 - bits));
    if ((ipv4[i] & mask) != (address[i] & mask)) return false;
  }
  return true;
}

std::string DestinationFilter::to_string() const {
  std::ostringstream out;
  if (prefix_length == 0) {
    out << "*";
  } else {
    out << int(address[0]) << '.' << int(address[1]) << '.' << int(address[2]) << '.' << int(address[3]);
    if (prefix_length != 32) out << '/' << prefix_length;
  }
  if (port != 0) out << ':' << port;
  return out.str();
}

bool NetemConfig::applies_to(const std::array<std::uint8_t, 4>& ipv4, std::uint32_t udp_port) const {
  if (destinations.empty()) return true;
  for (const auto& filter : destinations) {
    if (filter.matches(ipv4, udp_port)) return true;
  }
  return false;
}

NetemConfig parse_netem_spec(const std::string& spec, const std::string& source) {
  NetemConfig config;
  if (spec.empty()) return config;
  std::set<std::string> seen;
  std::size_t start = 0;
  while (start <= spec.size()) {
    std::size_t end = spec.find(',', start);
    if (end == std::string::npos) end = spec.size();
    const std::string field = spec.substr(start, end - start);
    start = end + 1;
    if (field.empty()) fail(source, "(spec)", "empty field in " + quoted(spec) + " (stray comma?)");
    const std::size_t eq = field.find('=');
    if (eq == std::string::npos || eq == 0) {
      fail(source, field, "field " + quoted(field) + " is not key=value");
    }
    const std::string key = field.substr(0, eq);
    const std::string value = field.substr(eq + 1);
    if (value.empty()) fail(source, key, "empty value");
    if (key != "dst" && !seen.insert(key).second) fail(source, key, "given more than once");

    if (key == "delay") {
      config.delay = parse_duration(source, key, value);
    } else if (key == "jitter") {
      config.jitter = parse_duration(source, key, value);
    } else if (key == "dist") {
      if (value == "uniform") config.distribution = JitterDistribution::kUniform;
      else if (value == "normal") config.distribution = JitterDistribution::kNormal;
      else fail(source, key, "value " + quoted(value) + " must be uniform or normal");
    } else if (key == "loss") {
      config.loss = parse_loss(source, value);
    } else if (key == "dst") {
      config.destinations.push_back(parse_destination(source, value));
    } else if (key == "seed") {
      std::uint64_t seed = 0;
      if (!parse_unsigned(value, seed)) {
        fail(source, key, "value " + quoted(value) + " must be an unsigned 64-bit integer");
      }
      config.seed = seed;
    } else if (key == "reorder") {
      // The booleans of every configuration file (config::parse_boolean).
      const std::optional<bool> reorder = skyarm::config::parse_boolean(value);
      if (!reorder) fail(source, key, "value " + quoted(value) + " must be true or false (or True, TRUE, False, FALSE)");
      config.reorder = *reorder;
    } else if (key == "limit") {
      config.limit_datagrams = parse_count(source, key, value);
    } else if (key == "limit_bytes") {
      config.limit_bytes = parse_count(source, key, value);
    } else {
      fail(source, key,
           "unknown field (known: delay, jitter, dist, loss, dst, seed, reorder, limit, limit_bytes)");
    }
    if (end == spec.size()) break;
  }
  if (config.delay + config.jitter > kMaxDelay) {
    fail(source, "jitter", "delay + jitter = " + format_duration(config.delay + config.jitter) +
                               " exceeds the 60 s maximum");
  }
  if (config.distribution == JitterDistribution::kUniform && config.jitter > config.delay) {
    fail(source, "jitter",
         "uniform jitter " + format_duration(config.jitter) + " exceeds delay " + format_duration(config.delay) +
             ": delay + U[-jitter, +jitter] must stay >= 0 (lower jitter or use dist=normal)");
  }
  if (seen.count("dist") && config.jitter.count() == 0) {
    fail(source, "dist", "given without jitter (dist only shapes jitter)");
  }
  return config;
}

std::string describe(const NetemConfig& config) {
  std::ostringstream out;
  out << "delay=" << format_duration(config.delay) << " jitter=" << format_duration(config.jitter)
      << " dist=" << (config.distribution == JitterDistribution::kNormal ? "normal" : "uniform")
      << " loss=" << config.loss << " dst=";
  if (config.destinations.empty()) {
    out << "all";
  } else {
    out << '[';
    for (std::size_t i = 0; i < config.destinations.size(); ++i) {
      out << (i ? " " : "") << config.destinations[i].to_string();
    }
    out << ']';
  }
  out << " reorder=" << (config.reorder ? "true" : "false") << " seed=" << config.seed
      << " limit=" << config.limit_datagrams << " datagrams/" << config.limit_bytes << " bytes";
  if (!config.shapes_traffic()) out << " (pass-through)";
  return out.str();
}

std::optional<NetemConfig> select_netem_config(const std::optional<std::string>& cli_spec) {
  if (cli_spec) return parse_netem_spec(*cli_spec, "--netem");
  const char* env = std::getenv(kNetemEnvironmentVariable);
  if (env == nullptr || *env == '\0') return std::nullopt;
  return parse_netem_spec(env, kNetemEnvironmentVariable);
}

}  // namespace skyarm::netem

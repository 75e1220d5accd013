#include "common/config/effective_config.h"

#include <cstdio>
#include <map>
#include <set>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "common/config/scenario_loader.h"

namespace skyarm::config {
namespace {

void check_entry(const std::string& key, const std::string& value) {
  if (key.empty()) throw std::invalid_argument("configuration entry with an empty key");
  if (key.find('=') != std::string::npos || key.find('\n') != std::string::npos) {
    throw std::invalid_argument("configuration key '" + key + "': holds '=' or a newline");
  }
  if (value.find('\n') != std::string::npos) {
    throw std::invalid_argument("configuration value of '" + key + "': holds a newline");
  }
}

/// Scalars as they are written (the emitter's shortest round-trip text); maps as key.sub;
/// sequences as key[i].
void flatten(const YAML::Node& node, const std::string& key, std::vector<EffectiveConfig::Entry>* out) {
  if (node.IsMap()) {
    for (const auto& kv : node) {
      const std::string sub = kv.first.as<std::string>();
      flatten(kv.second, key.empty() ? sub : key + "." + sub, out);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) flatten(node[i], key + "[" + std::to_string(i) + "]", out);
  } else {
    out->emplace_back(key, node.IsNull() ? std::string() : node.Scalar());
  }
}

}  // namespace

EffectiveConfig::EffectiveConfig(std::vector<Entry> entries) : entries_(std::move(entries)) {
  std::set<std::string> seen;
  for (const auto& [key, value] : entries_) {
    check_entry(key, value);
    if (!seen.insert(key).second) throw std::invalid_argument("configuration key '" + key + "': repeated");
  }
}

EffectiveConfig EffectiveConfig::of(const sim::Scenario& scenario, const std::string& mode) {
  std::vector<Entry> entries;
  entries.emplace_back("mode", mode);
  const YAML::Node root = YAML::Load(emit_scenario_yaml(scenario));
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key == "scenario") continue;  // the name: a label, not behaviour
    flatten(kv.second, key, &entries);
  }
  return EffectiveConfig(std::move(entries));
}

EffectiveConfig EffectiveConfig::parse(const std::string& text) {
  std::vector<Entry> entries;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw std::invalid_argument("configuration text line " + std::to_string(line_no) + ": '" + line +
                                  "' is not key=value");
    }
    entries.emplace_back(line.substr(0, eq), line.substr(eq + 1));
  }
  try {
    return EffectiveConfig(std::move(entries));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("configuration text: ") + e.what());
  }
}

std::string EffectiveConfig::text() const {
  std::string t;
  for (const auto& [key, value] : entries_) t += key + "=" + value + "\n";
  return t;
}

std::uint64_t EffectiveConfig::fingerprint() const {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64 offset basis
  for (const unsigned char c : text()) {
    h ^= c;
    h *= 1099511628211ull;  // FNV-1a 64 prime
  }
  return h;
}

std::string fingerprint_hex(std::uint64_t fingerprint) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fingerprint));
  return buf;
}

std::string EffectiveConfig::fingerprint_hex() const { return config::fingerprint_hex(fingerprint()); }

std::vector<KeyDifference> differences(const EffectiveConfig& ours, const EffectiveConfig& theirs) {
  const std::map<std::string, std::string> their_map(theirs.entries().begin(), theirs.entries().end());
  std::set<std::string> our_keys;
  std::vector<KeyDifference> out;
  for (const auto& [key, value] : ours.entries()) {
    our_keys.insert(key);
    const auto it = their_map.find(key);
    if (it == their_map.end()) {
      out.push_back({key, value, "(absent)"});
    } else if (it->second != value) {
      out.push_back({key, value, it->second});
    }
  }
  for (const auto& [key, value] : theirs.entries()) {
    if (!our_keys.count(key)) out.push_back({key, "(absent)", value});
  }
  return out;
}

std::string describe(const std::vector<KeyDifference>& diffs, std::size_t max_keys) {
  std::string s;
  for (std::size_t i = 0; i < diffs.size() && i < max_keys; ++i) {
    if (i > 0) s += ", ";
    s += diffs[i].key + " = " + diffs[i].theirs + " (here " + diffs[i].ours + ")";
  }
  if (diffs.size() > max_keys) s += ", and " + std::to_string(diffs.size() - max_keys) + " more";
  return s;
}

}  // namespace skyarm::config

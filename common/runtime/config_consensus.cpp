#include "common/runtime/config_consensus.h"

#include <stdexcept>

#include <spdlog/spdlog.h>


namespace skyarm::runtime {

msg::EffectiveConfig to_msg(const config::EffectiveConfig& c, const std::string& source_id, bool* truncated) {
  msg::EffectiveConfig m;
  m.header().source_id(source_id.substr(0, 64));
  m.header().state_seq(msg::kNoInput);
  m.header().reference_seq(msg::kNoInput);
  m.header().estimate_seq(msg::kNoInput);
  m.header().command_seq(msg::kNoInput);
  m.fingerprint(c.fingerprint());
  m.entry_count(static_cast<std::uint32_t>(c.entries().size()));
  const std::string text = c.text();
  // The IDL bound of `entries` (string<16384>).
  constexpr std::size_t kMaxText = 16384;
  *truncated = text.size() > kMaxText;
  if (!*truncated) m.entries(text);
  return m;
}

config::EffectiveConfig from_msg(const msg::EffectiveConfig& m) {
  config::EffectiveConfig c = config::EffectiveConfig::parse(m.entries().to_string());
  if (m.entries().size() != 0) {
    if (c.entries().size() != m.entry_count()) {
      throw std::invalid_argument("entry_count " + std::to_string(m.entry_count()) + " but " +
                                  std::to_string(c.entries().size()) + " entries");
    }
    if (c.fingerprint() != m.fingerprint()) throw std::invalid_argument("fingerprint does not match the entries");
  }
  return c;
}

ConfigAnnouncement::ConfigAnnouncement(Participant& participant, ClockMode mode, const std::string& source_id,
                                       const config::EffectiveConfig& config)
    : writer_(participant, mode), fingerprint_(config.fingerprint()) {
  bool truncated = false;
  msg::EffectiveConfig m = to_msg(config, source_id, &truncated);
  if (truncated) {
    spdlog::warn("configuration: {} entries do not fit the message; publishing the fingerprint only (peers "
                 "will see a difference without its keys)", config.entries().size());
  }
  if (!writer_.write(m)) spdlog::error("configuration: could not publish the effective configuration");
  spdlog::debug("configuration fingerprint {}", config.fingerprint_hex());
}

std::string ConfigVerdict::describe(const std::string& own_source) const {
  std::string s = "'" + source + "' runs with another configuration than '" + own_source + "'";
  if (!keys_known) return s + " (fingerprint " + config::fingerprint_hex(fingerprint) + "; its keys were not sent)";
  return s + ": " + config::describe(differences);
}

ConfigCheck::ConfigCheck(Participant& participant, ClockMode mode, std::string own_source, config::EffectiveConfig own,
                         Waker* waker)
    : own_source_(std::move(own_source)),
      own_(std::move(own)),
      own_fingerprint_(own_.fingerprint()),
      participant_(participant),
      mode_(mode),
      waker_(waker),
      reader_(std::make_unique<Reader<msg::EffectiveConfig>>(participant, mode, waker, ReaderMode::kQueue)) {}

void ConfigCheck::reread() {
  reader_.reset();
  reader_ = std::make_unique<Reader<msg::EffectiveConfig>>(participant_, mode_, waker_, ReaderMode::kQueue);
  received_ = 0;
  own_received_ = false;
}

std::vector<ConfigVerdict> ConfigCheck::poll() {
  std::vector<ConfigVerdict> fresh;
  scratch_.clear();
  reader_->take_all(&scratch_);
  for (const msg::EffectiveConfig& m : scratch_) {
    ++received_;
    const std::string source = m.header().source_id().to_string();
    if (source == own_source_) {
      own_received_ = true;
      continue;
    }
    ConfigVerdict v;
    v.source = source;
    v.fingerprint = m.fingerprint();
    v.matches = m.fingerprint() == own_fingerprint_;
    if (!v.matches) {
      if (m.entries().size() == 0) {
        v.keys_known = false;
      } else {
        try {
          v.differences = config::differences(own_, from_msg(m));
        } catch (const std::invalid_argument& e) {
          ++rejected_;
          spdlog::error("configuration from '{}' rejected: {}", source, e.what());
          continue;
        }
      }
    }
    const auto it = verdicts_.find(source);
    if (it != verdicts_.end() && it->second.fingerprint == v.fingerprint) continue;
    verdicts_[source] = v;
    fresh.push_back(std::move(v));
  }
  return fresh;
}

bool ConfigCheck::complete() const { return received_ >= static_cast<std::uint64_t>(reader_->matched()); }

std::string ConfigCheck::progress() const {
  std::string heard;
  auto add = [&heard](const std::string& source) { heard += (heard.empty() ? "'" : ", '") + source + "'"; };
  if (own_received_) add(own_source_);
  for (const auto& [source, v] : verdicts_) add(source);
  return std::to_string(received_) + " sample(s) from " + std::to_string(reader_->matched()) +
         " matched writer(s); heard from " + (heard.empty() ? std::string("none") : heard);
}

const ConfigVerdict* ConfigCheck::find(const std::string& source) const {
  const auto it = verdicts_.find(source);
  return it == verdicts_.end() ? nullptr : &it->second;
}

}  // namespace skyarm::runtime

#include "components/reference/node.h"

#include <spdlog/spdlog.h>

#include "common/config/yaml_reader.h"
#include "common/convert/convert.h"
#include "common/runtime/config_consensus.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"

namespace skyarm::components {

using runtime::ClockMode;
using runtime::Reader;
using runtime::ReaderMode;
using runtime::Received;
using runtime::Writer;

ReferenceConfig ReferenceConfig::load(const std::string& path) {
  ReferenceConfig c;
  config::YamlReader r(path);
  auto s = r.section("reference");
  s.string("source_id", &c.source_id);
  s.finish();
  r.finish();
  return c;
}

struct ReferenceNode::Impl {
  ReferenceConfig cfg;
  sim::Scenario scenario;
  runtime::CommonOptions common;
  ClockMode mode;

  runtime::Waker waker;
  runtime::ScopedWakerAttach attach{&waker};
  runtime::Participant participant;
  runtime::ConfigAnnouncement config_announcement;  // first: see config_consensus.h
  Reader<msg::SimControl> control_reader;
  Writer<msg::ReferenceSegment> writer;

  Received<msg::SimControl> control_rx;
  std::uint64_t control_seen = 0;
  std::uint64_t published = 0;

  Impl(const ReferenceConfig& c, const sim::Scenario& s, const runtime::CommonOptions& o)
      : cfg(c), scenario(s), common(o), mode(o.clock_mode()),
        participant(o.participant(cfg.source_id)),
        config_announcement(participant, mode, cfg.source_id, config::EffectiveConfig::of(s, runtime::to_string(mode))),
        control_reader(participant, mode, &waker, ReaderMode::kLatest),
        writer(participant, mode, {}, -1, &waker) {}

  /// The scenario's reference as the segment in force from t = 0.
  bool publish_segment() {
    msg::ReferenceSegment m;
    convert::HeaderFields hf;
    hf.seq = published;
    hf.sim_time = 0.0;
    hf.source_id = cfg.source_id;
    convert::fill_header(hf, &m.header());
    convert::to_msg(0.0, scenario.reference, &m);
    while (!writer.write(m)) {
      if (runtime::stop_requested()) return false;
      spdlog::warn("reference write blocked (a reliable reader is not acknowledging); retrying");
    }
    ++published;
    spdlog::info("reference segment {} published: eta_d(t) from t = 0 s ({} terms)", m.header().seq(),
                 m.terms().size());
    return true;
  }

  int run() {
    runtime::StartupWait wait(participant);
    wait.require_readers_of(writer, "a controller");
    if (!wait.wait(common.startup_timeout, waker)) return 0;
    if (!publish_segment()) return 0;
    while (!runtime::stop_requested()) {
      const auto g = waker.generation();
      if (control_reader.take_newer(&control_rx, &control_seen) &&
          control_rx.sample.command() == msg::SIM_SHUTDOWN) {
        spdlog::info("shutdown requested by '{}'", control_rx.sample.header().source_id().to_string());
        break;
      }
      waker.wait_for_change(g, std::chrono::milliseconds(100));
    }
    return 0;
  }
};

ReferenceNode::ReferenceNode(const ReferenceConfig& config, const sim::Scenario& scenario,
                             const runtime::CommonOptions& common)
    : impl_(std::make_unique<Impl>(config, scenario, common)) {}
ReferenceNode::~ReferenceNode() = default;
int ReferenceNode::run() { return impl_->run(); }
std::string ReferenceNode::summary() const {
  return "reference segments published " + std::to_string(impl_->published);
}

}  // namespace skyarm::components

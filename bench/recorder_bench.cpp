/// @file
/// The recorder benchmark's BASELINE (bench/recorder_bench.sh): a bare subscriber of every
/// SkyArm topic with the recorder's own readers (pass-through types, the same reader profiles,
/// the same 5 ms poll), which takes every sample and throws it away: no MCAP, no decoding, no
/// CSV. The logger's CPU share minus this one's is what recording costs over merely receiving.
///
///   bench_recorder_baseline --domain N [--mode realtime|lockstep] [--profiles FILE]
///                           [--participant-profile NAME]   (default: UDPv4 only)
///
/// Runs until SIGINT/SIGTERM or the plant's SIM_SHUTDOWN; prints the samples taken per topic.

#include <chrono>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/runtime/app.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/recording/raw_topic.h"

namespace fdds = ::eprosima::fastdds::dds;
namespace runtime = skyarm::runtime;
namespace recording = skyarm::recording;
namespace msg = skyarm::msg;

namespace {
class NullListener : public fdds::DataReaderListener {};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bare subscriber of every SkyArm topic (recorder benchmark baseline)"};
  int domain = 0;
  std::string mode_name = "realtime";
  std::string profiles = runtime::default_profiles_file();
  app.add_option("--domain", domain);
  app.add_option("--mode", mode_name);
  app.add_option("--profiles", profiles);
  std::string participant_profile = runtime::profile::kParticipantUdp;  // as the realtime recorder
  app.add_option("--participant-profile", participant_profile, "participant profile (default: UDPv4 only, as the realtime launch files' recorder)");
  CLI11_PARSE(app, argc, argv);
  runtime::install_signal_handling();
  const auto mode = mode_name == "lockstep" ? runtime::ClockMode::kLockstep : runtime::ClockMode::kRealtime;
  runtime::ParticipantOptions po;
  po.profiles_file = profiles;
  po.participant_profile = participant_profile;
  po.domain_id = domain;
  po.name = "bench/recorder-baseline";
  runtime::Participant participant(po);
  NullListener listener;
  std::vector<fdds::DataReader*> readers;
  for (const auto& t : runtime::kAllTopics) {
    readers.push_back(runtime::detail::create_reader(participant, t.name, recording::make_raw_type(t),
                                                     recording::recorder_profile(t, mode), &listener));
  }
  std::vector<std::uint64_t> taken(readers.size(), 0);
  recording::RawSample sample;
  fdds::SampleInfo info;
  bool shutdown = false;
  while (!runtime::stop_requested() && !shutdown) {
    for (std::size_t i = 0; i < readers.size(); ++i) {
      while (readers[i]->take_next_sample(&sample, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ++taken[i];
        if (std::string(runtime::kAllTopics[i].name) == runtime::topic::kSimControl) {
          msg::SimControl c;
          if (recording::decode(sample.bytes, &c) && c.command() == msg::SIM_SHUTDOWN) shutdown = true;
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < readers.size(); ++i) {
    std::cout << runtime::kAllTopics[i].name << ": " << taken[i] << "\n";
    total += taken[i];
    runtime::detail::delete_reader(participant, readers[i]);
  }
  std::cout << "baseline took " << total << " samples\n";
  return 0;
}

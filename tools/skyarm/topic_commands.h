#pragma once
/// @file
/// `skyarm topic list | echo | hz`: inspect a running SkyArm system over DDS discovery.
///
/// The tools are observers that must never disturb what they observe: their readers ask no
/// more than the writers they discovered offer (never a deadline, never a liveliness lease,
/// best-effort unless the writer is reliable AND the topic's profile is a KEEP_LAST one), so
/// they always match and never apply back-pressure (a reliable reader on a lockstep KEEP_ALL
/// writer could throttle the loop). Base QoS comes from the XML profiles: `status_reader` for
/// status-like topics (reliable, transient-local: echo shows the last status at once) and
/// `recorder_reader` for the rest; only the ownership kind is copied from the writer, because
/// Fast DDS matches only equal kinds (the command topic is EXCLUSIVE).

#include <CLI/CLI.hpp>

namespace skyarm::tools {

/// Adds the `topic` subcommand and its `list`, `echo`, `hz` subcommands.
void register_topic_commands(CLI::App& app, int* exit_code);

}  // namespace skyarm::tools

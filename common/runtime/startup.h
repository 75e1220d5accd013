#pragma once
/// @file
/// Waiting for peers at startup, saying what is missing, with a timeout.
///
/// A component lists what it needs before its loop may start: typically "each of my readers
/// matched at least one writer" and "each of my writers matched at least N readers". DEADLINE
/// never fires before the first sample, so without this a component whose peer never starts
/// would wait silently. The wait logs what it is still waiting for every few seconds and, on
/// timeout, throws StartupTimeout whose message names every unmet requirement and the
/// participants that were discovered (components exit 1 on it).

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/runtime/participant.h"

namespace skyarm::runtime {

class StartupTimeout : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class StartupWait {
 public:
  explicit StartupWait(Participant& participant) : participant_(participant) {}

  /// A requirement: `what` describes it ("a writer of skyarm/plant/state (the plant)"),
  /// `current` returns the present count, `required` the minimum.
  void require(std::string what, std::function<int()> current, int required = 1);

  template <class T>
  void require_writer_for(const Reader<T>& reader, const std::string& who, int required = 1) {
    require(std::string("a writer of ") + reader.topic_name() + " (" + who + ")",
            [&reader] { return reader.matched(); }, required);
  }
  template <class T>
  void require_readers_of(const Writer<T>& writer, const std::string& who, int required = 1) {
    require(std::to_string(required) + " reader(s) of " + writer.topic_name() + " (" + who + ")",
            [&writer] { return writer.matched(); }, required);
  }

  /// Blocks until every requirement holds. `timeout_s` <= 0 waits forever. Returns false if a
  /// stop was requested meanwhile; throws StartupTimeout on timeout.
  bool wait(double timeout_s, Waker& waker);

  /// Unmet requirements now, e.g. {"a writer of skyarm/plant/state (the plant): 0 of 1"}.
  std::vector<std::string> missing() const;

 private:
  struct Requirement {
    std::string what;
    std::function<int()> current;
    int required;
  };
  Participant& participant_;
  std::vector<Requirement> requirements_;
};

}  // namespace skyarm::runtime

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
///
/// Secured start retry (docs/security.md, "A secured start that stalls"): Fast DDS 2.9.1 can
/// leave a pair of secured participants started together unmatched for good (both discovered
/// the other, the authentication handshake never completes, and nothing retries it). A
/// secured participant whose `startup_retry_s` is set therefore gives up waiting
/// after that many seconds and throws StartupStalled; run_component then runs the component's
/// body again, which makes a new participant (a new GUID prefix: both sides of the stuck pair
/// start from fresh state), with the retry period doubled and the startup timeout reduced by
/// the time already spent, so the total wait stays bounded by --startup-timeout.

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

/// A secured start still unmet after the participant's `startup_retry_s` (and before the
/// startup timeout): the caller should destroy the component and create it again. The message
/// names what was missing, this participant's GUID and every peer's authentication state.
class StartupStalled : public StartupTimeout {
 public:
  StartupStalled(const std::string& what, double waited_s) : StartupTimeout(what), waited_s_(waited_s) {}
  /// Seconds this wait lasted.
  double waited_s() const { return waited_s_; }

 private:
  double waited_s_;
};

class StartupWait {
 public:
  explicit StartupWait(Participant& participant) : participant_(participant) {}

  /// A requirement: `what` describes it ("a writer of skyarm/plant/state (the plant)"),
  /// `current` returns the present count, `required` the minimum; `detail`, if set, says more
  /// while it is unmet (which peers were heard from).
  void require(std::string what, std::function<int()> current, int required = 1,
               std::function<std::string()> detail = {});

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
  /// stop was requested meanwhile; throws StartupTimeout on timeout, and StartupStalled (a
  /// secured participant with `startup_retry_s` > 0) once that much time passed before it.
  bool wait(double timeout_s, Waker& waker);

  /// Unmet requirements now, e.g. {"a writer of skyarm/plant/state (the plant): 0 of 1"}.
  std::vector<std::string> missing() const;

 private:
  struct Requirement {
    std::string what;
    std::function<int()> current;
    int required;
    std::function<std::string()> detail;
  };
  Participant& participant_;
  std::vector<Requirement> requirements_;
};

}  // namespace skyarm::runtime

#pragma once
/// @file
/// Participant options for integration tests, on a domain no other running test holds
/// (tests/common/test_domain.h).

#include "common/runtime/participant.h"
#include "tests/common/test_domain.h"

namespace skyarm::testing {

inline int unique_domain() { return acquire_test_domain(); }

inline runtime::ParticipantOptions test_participant(int domain, const char* name) {
  runtime::ParticipantOptions o;
  o.profiles_file = SKYARM_SOURCE_DIR "/deploy/qos/skyarm_profiles.xml";
  o.domain_id = domain;
  o.name = name;
  return o;
}

}  // namespace skyarm::testing

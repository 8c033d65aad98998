// A DDS domain of an end-to-end test's own. `make test` runs up to three of these tests at once,
// each in a process of its own (Makefile, E2E_JOBS); every test has its own slot k, so no two tests
// of one run of the suite share a domain whatever their process ids. The process id spreads runs
// of the suite from other build trees on the same host over the domains: 1 + (pid % 14) * 16 + k,
// 1 to 224 (Cyclone's port mapping allows up to 232; 230 is left empty for the tests of a domain
// with no server, jobs_e2e_test.cpp).
#pragma once

#include <unistd.h>

#include <cstdint>

namespace wardfleet::testing {

// The slots, one per test.
enum class E2eSlot : std::uint32_t {
  kCrossing = 0,
  kKilled = 1,
  kIsnSilent = 2,
  kLoss = 3,
  kInvalid = 4,
  kUnknown = 5,
  kCrossingEmpty = 6,
  kJobRequests = 7,
  kJobNoStore = 8,
  kJobAlarm = 9,
  kJobDemo = 10,
  kJobKill9 = 11,
  kJobByHand = 12,
};

inline std::uint32_t TestDomain(E2eSlot slot) {
  return 1 + static_cast<std::uint32_t>(getpid() % 14) * 16 + static_cast<std::uint32_t>(slot);
}

}  // namespace wardfleet::testing

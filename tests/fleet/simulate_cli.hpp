// `wardfleet simulate` through the command line, a process per run (OMPL's seed is per process):
// shared by the ward-simulation tests (ward_simulation_test.cpp) and the long 30-job wards
// (ward_long_test.cpp).
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

namespace wardfleet::testing {

struct CliRun {
  int status = -1;
  std::string out;  // stdout and stderr
};

inline CliRun Simulate(const std::string& args) {
  const std::string cmd = std::string(WARDFLEET_BINARY) + " simulate " + args + " 2>&1";
  CliRun run;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return run;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) run.out += buf.data();
  const int raw = pclose(p);
  run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return run;
}

// The run's --json summary; a failed run or unparsable output fails the calling test.
inline nlohmann::json SimulateJson(const std::string& args) {
  const CliRun run = Simulate(args + " --json");
  EXPECT_EQ(run.status, 0) << run.out;
  return nlohmann::json::parse(run.out, nullptr, false);
}

}  // namespace wardfleet::testing

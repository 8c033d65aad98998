// `wardfleet simulate` through the command line, a process per run (OMPL's seed is per process):
// shared by the ward-simulation tests (ward_simulation_test.cpp) and the long 30-job wards
// (ward_long_test.cpp).
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

namespace wardfleet::testing {

struct CliRun {
  int status = -1;
  std::string out;  // standard output: the summary, the JSON
  std::string err;  // standard error: errors, progress lines
  std::string all() const { return out + err; }
};

inline CliRun Simulate(const std::string& args) {
  // Standard error to a file of its own (one per test process, as ctest runs them in parallel),
  // so that the JSON on standard output is parsed alone.
  const std::filesystem::path err_file =
      std::filesystem::temp_directory_path() /
      ("wardfleet_simulate_test_stderr_" + std::to_string(getpid()));
  const std::string cmd =
      std::string(WARDFLEET_BINARY) + " simulate " + args + " 2>" + err_file.string();
  CliRun run;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return run;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) run.out += buf.data();
  const int raw = pclose(p);
  run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream err(err_file);
  run.err.assign(std::istreambuf_iterator<char>(err), std::istreambuf_iterator<char>());
  std::filesystem::remove(err_file);
  return run;
}

// The run's --json summary; a failed run or unparsable output fails the calling test.
inline nlohmann::json SimulateJson(const std::string& args) {
  const CliRun run = Simulate(args + " --json");
  EXPECT_EQ(run.status, 0) << run.all();
  return nlohmann::json::parse(run.out, nullptr, false);
}

}  // namespace wardfleet::testing

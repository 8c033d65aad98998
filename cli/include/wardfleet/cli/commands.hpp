#pragma once
// The `wardfleet` command line: one function per command, each returning the process exit status.
// This is the edge where errors from the core become messages and exit codes.

#include <string>
#include <vector>

namespace wardfleet::cli {

/// Runs `wardfleet ARGS...`; returns the exit status: 0 success, 1 a planning outcome that is not
/// ok
/// (`route`, `map render --route`), 2 bad input, 3 output failure (docs/cli.md).
int RunCommandLine(int argc, char** argv);

}  // namespace wardfleet::cli

#pragma once
// `wardfleet sim`: the simulated ward as a DDS process (docs/sim.md). Internal to cli/.

namespace CLI {
class App;
}

namespace wardfleet::cli {

/// Adds the `sim` subcommand to `app`. Its callback runs the simulator when the command line names
/// it, and ends the parse with CLI::Success (exit 0) when the run completed, or CLI::RuntimeError
/// with exit status 2 and a one-line message on standard error for bad input (an unknown place,
/// ISN or kind, an id over 64 characters, an unreadable facility file) or a DDS failure.
void AddSimCommand(CLI::App& app);

}  // namespace wardfleet::cli

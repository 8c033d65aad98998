#pragma once
// `wardfleet simulate`: the ward's fleet doing a seeded stream of jobs on a simulated clock
// (runs/ward_sim.hpp, docs/sim.md). Internal to cli/.

namespace CLI {
class App;
}

namespace wardfleet::cli {

/// Adds the `simulate` subcommand. Its callback runs the simulation when the command line names
/// it and ends the parse with CLI::Success (exit 0) after a run, or CLI::RuntimeError with exit
/// status 2 and a one-line message on standard error for bad input (an unknown robot, a
/// facility that cannot host the fleet, an unreadable facility file).
void AddSimulateCommand(CLI::App& app);

}  // namespace wardfleet::cli

# The in-process runs: the paper's scenario runs, the fleet scenarios and the ward simulations,
# the core's fleet step driven against a simulated plant on a simulated clock (docs/fleet.md). The
# plant is the controller's vehicle model integrated here (RK4); architecture.md allows sim/ too,
# which these runs do not need.
wardfleet_module(runs
  SOURCES
    src/fleet_runner.cpp
    src/free_run.cpp
    src/reference_path.cpp
    src/report.cpp
    src/runner.cpp
    src/scenario.cpp
    src/ward_sim.cpp
  MODULES controller map planner fleet
  LIBRARIES yaml-cpp nlohmann_json::nlohmann_json)

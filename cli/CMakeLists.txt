# The wardfleet binary: one file per command group (parsing, exit codes), the only code that knows
# every module (docs/cli.md).
wardfleet_module(cli
  SOURCES
    src/child_process.cpp
    src/commands.cpp
    src/demo_command.cpp
    src/demo_facility.cpp
    src/demo_jobs.cpp
    src/fleet_cli.cpp
    src/job_cli.cpp
    src/map_commands.cpp
    src/progress.cpp
    src/serve_config.cpp
    src/sim_command.cpp
    src/simulate_command.cpp
    src/status_command.cpp
  MODULES controller map planner fleet proto server sim runs figures
  LIBRARIES CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(wardfleet_cli PRIVATE WARDFLEET_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  WARDFLEET_VERSION="${PROJECT_VERSION}")

add_executable(wardfleet src/main.cpp)
target_link_libraries(wardfleet PRIVATE wardfleet::cli)
set_target_properties(wardfleet PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

find_package(spdlog REQUIRED)

wardfleet_module(server
  SOURCES
    src/commands.cpp
    src/map_commands.cpp
    src/sim_command.cpp
    src/simulate_command.cpp
    src/validation.cpp
    src/progress.cpp
    src/run_stats.cpp
    src/worker_pool.cpp
    src/fleet_cli.cpp
    src/serve_command.cpp
    src/serve_config.cpp
    src/job_desk.cpp
    src/job_cli.cpp
    src/status_command.cpp
    src/demo_command.cpp
    src/demo_jobs.cpp
    src/demo_facility.cpp
    src/child_process.cpp
  MODULES controller map planner fleet proto sim
  LIBRARIES CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(wardfleet_server PRIVATE WARDFLEET_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  WARDFLEET_VERSION="${PROJECT_VERSION}")

add_executable(wardfleet src/main.cpp)
target_link_libraries(wardfleet PRIVATE wardfleet::server)
set_target_properties(wardfleet PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

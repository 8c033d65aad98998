# The serve process: the fleet step at 10 Hz with DDS at the edge (docs/server.md).
find_package(spdlog REQUIRED)

wardfleet_module(server
  SOURCES
    src/job_desk.cpp
    src/run_stats.cpp
    src/serve.cpp
    src/validation.cpp
    src/worker_pool.cpp
  MODULES controller map planner fleet proto
  LIBRARIES nlohmann_json::nlohmann_json spdlog::spdlog)

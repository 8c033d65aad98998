wardfleet_module(sim
  SOURCES
    src/figures.cpp
    src/fleet_runner.cpp
    src/dds_sim.cpp
    src/isn_sensor.cpp
    src/json_output.cpp
    src/people.cpp
    src/plot.cpp
    src/reference_path.cpp
    src/robot_sim.cpp
    src/report.cpp
    src/runner.cpp
    src/scenario.cpp
    src/truth.cpp
    src/ward_sim.cpp
  MODULES controller map planner fleet proto
  LIBRARIES yaml-cpp nlohmann_json::nlohmann_json PkgConfig::CAIRO spdlog::spdlog)

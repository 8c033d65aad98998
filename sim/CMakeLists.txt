# The simulated world: robots (plant, firmware watchdog), ISNs, people and ground truth, and the
# DDS process that talks to the server exactly as real robots and ISNs would (docs/sim.md).
wardfleet_module(sim
  SOURCES
    src/dds_sim.cpp
    src/isn_sensor.cpp
    src/people.cpp
    src/robot_sim.cpp
    src/truth.cpp
  MODULES controller map proto
  LIBRARIES nlohmann_json::nlohmann_json spdlog::spdlog)

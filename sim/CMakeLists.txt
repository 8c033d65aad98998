wardfleet_module(sim
  SOURCES
    src/figures.cpp
    src/isn_sensor.cpp
    src/plot.cpp
    src/reference_path.cpp
    src/report.cpp
    src/runner.cpp
    src/scenario.cpp
  MODULES controller map
  LIBRARIES yaml-cpp nlohmann_json::nlohmann_json PkgConfig::CAIRO)

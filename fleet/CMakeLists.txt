wardfleet_module(fleet
  SOURCES src/coordinator.cpp src/robot.cpp
  MODULES controller map planner)

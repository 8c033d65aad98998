wardfleet_module(fleet
  SOURCES src/allocation.cpp src/coordinator.cpp src/delay.cpp src/event.cpp src/fleet.cpp src/heading_probe.cpp src/job.cpp src/job_manager.cpp src/section_traffic.cpp src/pairwise_deadlock.cpp src/job_store.cpp
    src/robot.cpp src/sections.cpp src/standstill_watch.cpp src/task.cpp src/travel_times.cpp
  MODULES controller map planner
  LIBRARIES SQLite::SQLite3)

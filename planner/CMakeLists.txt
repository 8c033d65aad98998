wardfleet_module(planner
  SOURCES
    src/planner.cpp
    src/trajectory.cpp
  MODULES map controller
  LIBRARIES Eigen3::Eigen ${OMPL_LIBRARIES})
# OMPL's (and Boost's) headers stay private to planner/: planner.hpp keeps them behind a pimpl, so
# that only planner.cpp pays for compiling them.
target_include_directories(wardfleet_planner PRIVATE ${OMPL_INCLUDE_DIRS})

wardfleet_module(controller
  SOURCES
    src/apf.cpp
    src/checks.cpp
    src/candidates.cpp
    src/dock.cpp
    src/geometry.cpp
    src/model.cpp
    src/mpc.cpp
    src/obstacle.cpp
    src/path_tracker.cpp
    src/robot_catalogue.cpp
    src/qp_solver.cpp
    src/settings.cpp
    src/speed_limit.cpp
    src/turn_in_place.cpp
  LIBRARIES Eigen3::Eigen)

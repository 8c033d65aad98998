find_package(GTest REQUIRED)
include(GoogleTest)
# Ipopt is the independent reference the QP solver is tested against (test-only dependency).
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

# One test executable per module folder: tests/<folder>/<unit>_test.cpp.
function(wardfleet_tests folder)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(tests_${folder} ${ARG_SOURCES})
  target_link_libraries(tests_${folder} PRIVATE ${ARG_LIBRARIES} GTest::gtest_main)
  target_compile_definitions(tests_${folder} PRIVATE
    WARDFLEET_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    WARDFLEET_BINARY="$<TARGET_FILE:wardfleet>")
  gtest_discover_tests(tests_${folder} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

wardfleet_tests(controller
  SOURCES
    controller/apf_test.cpp
    controller/candidates_test.cpp
    controller/checks_test.cpp
    controller/dock_test.cpp
    controller/geometry_test.cpp
    controller/model_test.cpp
    controller/mpc_test.cpp
    controller/obstacle_test.cpp
    controller/path_tracker_test.cpp
    controller/qp_solver_test.cpp
    controller/settings_test.cpp
    controller/speed_limit_test.cpp
    controller/turn_in_place_test.cpp
  LIBRARIES wardfleet::controller PkgConfig::IPOPT)

wardfleet_tests(map
  SOURCES
    map/assignment_test.cpp
    map/facility_test.cpp
    map/floor_generator_test.cpp
    map/grid_test.cpp
    map/isn_health_test.cpp
    map/localisation_test.cpp
    map/tracker_test.cpp
    map/world_map_test.cpp
  LIBRARIES wardfleet::map wardfleet::sim)

wardfleet_tests(planner
  SOURCES
    planner/closed_loop_test.cpp
    planner/route_test.cpp
  LIBRARIES wardfleet::planner wardfleet::sim)

wardfleet_tests(fleet
  SOURCES
    fleet/allocation_test.cpp
    fleet/coordinator_test.cpp
    fleet/delay_test.cpp
    fleet/event_test.cpp
    fleet/fleet_test.cpp
    fleet/heading_probe_test.cpp
    fleet/job_manager_test.cpp
    fleet/job_store_test.cpp
    fleet/job_test.cpp
    fleet/sections_test.cpp
    fleet/traffic_test.cpp
    fleet/ward_simulation_test.cpp
  LIBRARIES wardfleet::fleet nlohmann_json::nlohmann_json)
# The fleet scenarios run through the built binary (a process each: coordinator_test.cpp).
add_dependencies(tests_fleet wardfleet)

# Routes from every place on generated floors (a bed's and a cart's): about a minute in Release.
add_executable(tests_generated_floors planner/generated_floor_routes_test.cpp)
target_link_libraries(tests_generated_floors PRIVATE wardfleet::planner GTest::gtest_main)
gtest_discover_tests(tests_generated_floors DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS long)

# A bed out of every dead end of the generated floors, alone on the floor: minutes in Release.
add_executable(tests_dead_ends fleet/dead_ends_test.cpp)
target_link_libraries(tests_dead_ends PRIVATE wardfleet::fleet GTest::gtest_main)
gtest_discover_tests(tests_dead_ends DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS long)

# Four robots at a four-way crossing in all 24 orders of arrival: about two minutes in Release.
add_executable(tests_crossing_orders runs/crossing_orders_test.cpp)
target_link_libraries(tests_crossing_orders PRIVATE wardfleet::runs GTest::gtest_main)
gtest_discover_tests(tests_crossing_orders DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS long)

# The 30-job wards (6 robots, up to 2 simulated hours each). LABELS long: minutes in Release, past
# the timeout under the sanitizers, so `make test-asan` leaves them out (ctest -LE "e2e|long").
add_executable(tests_ward_long fleet/ward_long_test.cpp)
target_link_libraries(tests_ward_long PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(tests_ward_long PRIVATE WARDFLEET_BINARY="$<TARGET_FILE:wardfleet>")
add_dependencies(tests_ward_long wardfleet)
gtest_discover_tests(tests_ward_long DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS long)

wardfleet_tests(proto
  SOURCES proto/dds_test.cpp proto/json_output_test.cpp proto/topics_test.cpp
  LIBRARIES wardfleet::proto)

# The simulated world.
wardfleet_tests(sim
  SOURCES
    sim/dds_sim_test.cpp
    sim/firmware_test.cpp
    sim/people_test.cpp
    sim/truth_test.cpp
  LIBRARIES wardfleet::sim)

# The in-process runs.
wardfleet_tests(runs
  SOURCES
    runs/closed_loop_test.cpp
    runs/reference_path_test.cpp
    runs/scenario_test.cpp
  LIBRARIES wardfleet::runs)

wardfleet_tests(figures
  SOURCES figures/plot_test.cpp
  LIBRARIES wardfleet::figures PkgConfig::CAIRO)

# server/'s deterministic pieces (no DDS, no clock): message validation.
wardfleet_tests(server
  SOURCES server/validation_test.cpp
  LIBRARIES wardfleet::server)

# The command line: cli_test runs the built binary (a process each); progress_test is a unit.
wardfleet_tests(cli
  SOURCES
    cli/cli_test.cpp
    cli/progress_test.cpp
  LIBRARIES wardfleet::cli nlohmann_json::nlohmann_json)
add_dependencies(tests_cli wardfleet)

# End to end: serve and sim as separate processes over loopback, in real time (docs/server.md),
# each test on a DDS domain of its own (e2e/test_domain.hpp). LABELS e2e: leave them out where the
# cycle cannot keep its period (ctest -LE e2e, e.g. under the sanitizers). They take about a quarter
# of a core each but must not share the machine with busy tests: `make test` runs them after the
# rest, three at a time (Makefile, E2E_JOBS).
add_executable(tests_e2e e2e/e2e_test.cpp e2e/jobs_e2e_test.cpp)
target_link_libraries(tests_e2e PRIVATE wardfleet::cli wardfleet::sim GTest::gtest_main)
target_compile_definitions(tests_e2e PRIVATE WARDFLEET_BINARY="$<TARGET_FILE:wardfleet>")
add_dependencies(tests_e2e wardfleet)
gtest_discover_tests(tests_e2e DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 420 LABELS e2e)

find_package(benchmark REQUIRED)

# build/bench/<name>: Google Benchmark executables.
function(wardfleet_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBRARIES} benchmark::benchmark_main)
  target_compile_definitions(${name} PRIVATE WARDFLEET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endfunction()

wardfleet_bench(bench_controller SOURCES bench_controller.cpp LIBRARIES wardfleet::runs)
wardfleet_bench(bench_map SOURCES bench_map.cpp LIBRARIES wardfleet::sim)
# bench_planner has its own main(): OMPL's global seed is set before anything else.
add_executable(bench_planner bench_planner.cpp)
target_link_libraries(bench_planner PRIVATE wardfleet::planner benchmark::benchmark)
set_target_properties(bench_planner PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
wardfleet_bench(bench_qp SOURCES bench_qp.cpp LIBRARIES wardfleet::controller)
# bench_server: one whole server cycle (issue 4); its own main() seeds OMPL first. The worker pool
# is server/'s internal one.
add_executable(bench_server bench_server.cpp)
target_link_libraries(bench_server PRIVATE wardfleet::server benchmark::benchmark)
target_include_directories(bench_server PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
set_target_properties(bench_server PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
# bench_jobs: job request to acknowledgement over DDS on loopback (issue 5), through server/'s
# JobDesk around the real job manager and store.
add_executable(bench_jobs bench_jobs.cpp)
target_link_libraries(bench_jobs PRIVATE wardfleet::server benchmark::benchmark)
set_target_properties(bench_jobs PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

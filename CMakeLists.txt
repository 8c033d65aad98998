cmake_minimum_required(VERSION 3.25)
project(wardfleet VERSION 0.1.0 LANGUAGES C CXX)

# wardfleet: fleet coordination server for hospital robots. See README.md and DEVELOPERS.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(WARDFLEET_WERROR "Treat compiler warnings as errors" ON)
option(WARDFLEET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(WARDFLEET_BUILD_TESTS "Build the test suite" ON)
option(WARDFLEET_BUILD_BENCH "Build the benchmarks" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
# GCC 12's -Wrestrict misfires on std::string concatenation at -O2/-O3 (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(WARDFLEET_WERROR)
  add_compile_options(-Werror)
endif()
if(WARDFLEET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/WardfleetModules.cmake)

# Third-party packages (all Debian 12; see DEVELOPERS.md).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(octomap 1.9 REQUIRED)
find_package(ompl 1.5 REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(spdlog REQUIRED)
find_package(SQLite3 REQUIRED)  # fleet/: the durable job store

# The modules, in dependency order (architecture.md). Each folder is one library target.
add_subdirectory(controller)
add_subdirectory(map)
add_subdirectory(planner)
add_subdirectory(fleet)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(sim)
add_subdirectory(runs)
add_subdirectory(figures)
add_subdirectory(cli)

if(WARDFLEET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(WARDFLEET_BUILD_BENCH)
  add_subdirectory(bench)
endif()
include(cmake/Packaging.cmake)

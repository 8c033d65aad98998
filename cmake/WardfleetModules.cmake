# One library target per top-level folder, and the dependency arrows of
# ../shared/design/architecture.md as the link graph: linking a module that the table does not
# allow is a configure error, not a convention. Headers live in <folder>/include/wardfleet/<folder>/
# and are visible only to targets that link the module.

set(WARDFLEET_ALLOWED_controller "")
set(WARDFLEET_ALLOWED_map controller)
set(WARDFLEET_ALLOWED_planner map controller)
set(WARDFLEET_ALLOWED_fleet controller planner map)
set(WARDFLEET_ALLOWED_proto "")
set(WARDFLEET_ALLOWED_server controller map planner fleet proto)
# sim/: the simulated world (robots, ISNs, people, truth) and its DDS process; never fleet/.
set(WARDFLEET_ALLOWED_sim controller map proto)
# runs/: the in-process runs, the fleet step driven against a simulated plant on a simulated clock.
set(WARDFLEET_ALLOWED_runs controller map planner fleet sim)
# figures/: plots, figures and replays from the runs' results.
set(WARDFLEET_ALLOWED_figures controller map runs)
# cli/: the wardfleet binary, the only code that knows every module.
set(WARDFLEET_ALLOWED_cli controller map planner fleet proto server sim runs figures)

# wardfleet_module(NAME SOURCES ... MODULES <wardfleet modules> LIBRARIES <third-party targets>)
function(wardfleet_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;MODULES;LIBRARIES" ${ARGN})
  if(NOT DEFINED WARDFLEET_ALLOWED_${name})
    message(FATAL_ERROR "wardfleet_module: '${name}' is not a module of architecture.md")
  endif()
  foreach(dep IN LISTS ARG_MODULES)
    if(NOT dep IN_LIST WARDFLEET_ALLOWED_${name})
      message(FATAL_ERROR
        "wardfleet_module: ${name}/ may not depend on ${dep}/ (allowed: ${WARDFLEET_ALLOWED_${name}})")
    endif()
  endforeach()
  add_library(wardfleet_${name} STATIC ${ARG_SOURCES})
  add_library(wardfleet::${name} ALIAS wardfleet_${name})
  target_include_directories(wardfleet_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  list(TRANSFORM ARG_MODULES PREPEND wardfleet::)
  target_link_libraries(wardfleet_${name} PUBLIC ${ARG_MODULES} ${ARG_LIBRARIES})
endfunction()

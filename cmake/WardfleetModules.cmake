# One library target per top-level folder, and the dependency arrows of
# ../shared/design/architecture.md as the link graph: linking a module that the table does not
# allow is a configure error, not a convention. Headers live in <folder>/include/wardfleet/<folder>/
# and are visible only to targets that link the module.

set(WARDFLEET_ALLOWED_controller "")
set(WARDFLEET_ALLOWED_map controller)
set(WARDFLEET_ALLOWED_planner map controller)
set(WARDFLEET_ALLOWED_fleet controller planner map)
set(WARDFLEET_ALLOWED_proto "")
# sim/ drives the same core as the server in its in-process fleet simulation (docs/fleet.md).
set(WARDFLEET_ALLOWED_sim controller map planner fleet proto)
set(WARDFLEET_ALLOWED_server controller map planner fleet proto sim)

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

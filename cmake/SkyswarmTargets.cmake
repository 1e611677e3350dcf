# Warning flags for the project's own targets (generated code gets none of these).
function(skyswarm_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Woverloaded-virtual)
  if(SKYSWARM_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# skyswarm_library(name SOURCES ... DEPS ...): a static library of the project, includes from the repo root.
function(skyswarm_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  skyswarm_warnings(${name})
endfunction()

# skyswarm_executable(name SOURCES ... DEPS ...): lands in build/bin.
function(skyswarm_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  skyswarm_warnings(${name})
endfunction()

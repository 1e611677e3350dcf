# IDL types, generated at build time with fastddsgen into the build tree (nothing generated is committed).
# -typeobject keeps the type objects so that tools (the spy, other vendors) can learn the types.
set(IDL_FILES common.idl world.idl agent.idl)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated/idl)
file(MAKE_DIRECTORY ${GEN_DIR})

set(GEN_SOURCES)
set(GEN_HEADERS)
set(GEN_COMMANDS)
set(TYPE_SOURCES)
foreach(idl ${IDL_FILES})
  get_filename_component(stem ${idl} NAME_WE)
  list(APPEND GEN_SOURCES ${GEN_DIR}/${stem}.cxx ${GEN_DIR}/${stem}PubSubTypes.cxx ${GEN_DIR}/${stem}TypeObject.cxx)
  list(APPEND GEN_HEADERS ${GEN_DIR}/${stem}.h ${GEN_DIR}/${stem}PubSubTypes.h ${GEN_DIR}/${stem}TypeObject.h)
  list(APPEND TYPE_SOURCES ${GEN_DIR}/${stem}.cxx)
  list(APPEND GEN_COMMANDS COMMAND ${FASTDDSGEN} -replace -cs -typeobject -I ${CMAKE_CURRENT_SOURCE_DIR}
                                   -d ${GEN_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${idl})
endforeach()

# One command for all files: fastddsgen regenerates the included common.idl with every file that includes it,
# so separate commands would race on common.cxx.
add_custom_command(
  OUTPUT ${GEN_SOURCES} ${GEN_HEADERS}
  ${GEN_COMMANDS}
  # fastddsgen 2.3 makes every constructor of every type re-register all type objects (a map search per
  # call): a LidarScan with 5760 points did it 5760 times, and a lockstep tick took 1.5 ms instead of
  # 0.3 ms. The participant registers them once (common/dds/participant.cpp), so drop those calls.
  COMMAND sed -i -E "/^[[:space:]]+register[A-Za-z0-9_]+Types\\(\\);[[:space:]]*$/d" ${TYPE_SOURCES}
  DEPENDS ${IDL_FILES}
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  COMMENT "fastddsgen ${IDL_FILES}"
  VERBATIM)

# Every type in one IDL text (idl/idl_text.hpp), for the omgidl schemas of recordings.
set(IDL_SOURCES)
foreach(idl ${IDL_FILES})
  list(APPEND IDL_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${idl})
endforeach()
add_custom_command(
  OUTPUT ${GEN_DIR}/idl_text.hpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${GEN_DIR}/idl_text.hpp "-DSOURCES=${IDL_SOURCES}" -P
          ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  DEPENDS ${IDL_FILES} embed_idl.cmake
  COMMENT "embedding ${IDL_FILES}"
  VERBATIM)

add_library(swarm_idl STATIC ${GEN_SOURCES} ${GEN_HEADERS} ${GEN_DIR}/idl_text.hpp)
# Consumers include "idl/world.h"; the generated files include each other by bare name.
target_include_directories(swarm_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated ${GEN_DIR})
target_link_libraries(swarm_idl PUBLIC fastrtps fastcdr)
set_target_properties(swarm_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)

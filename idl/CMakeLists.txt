# IDL types, generated at build time with fastddsgen into the build tree (nothing generated is committed).
# -typeobject keeps the type objects so that tools (the spy, other vendors) can learn the types.
set(IDL_FILES common.idl world.idl agent.idl)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated/idl)
file(MAKE_DIRECTORY ${GEN_DIR})

set(GEN_SOURCES)
set(GEN_HEADERS)
foreach(idl ${IDL_FILES})
  get_filename_component(stem ${idl} NAME_WE)
  set(outs ${GEN_DIR}/${stem}.cxx ${GEN_DIR}/${stem}PubSubTypes.cxx ${GEN_DIR}/${stem}TypeObject.cxx)
  set(hdrs ${GEN_DIR}/${stem}.h ${GEN_DIR}/${stem}PubSubTypes.h ${GEN_DIR}/${stem}TypeObject.h)
  add_custom_command(
    OUTPUT ${outs} ${hdrs}
    COMMAND ${FASTDDSGEN} -replace -cs -typeobject -I ${CMAKE_CURRENT_SOURCE_DIR} -d ${GEN_DIR}
            ${CMAKE_CURRENT_SOURCE_DIR}/${idl}
    DEPENDS ${IDL_FILES}
    COMMENT "fastddsgen ${idl}"
    VERBATIM)
  list(APPEND GEN_SOURCES ${outs})
  list(APPEND GEN_HEADERS ${hdrs})
endforeach()

add_library(swarm_idl STATIC ${GEN_SOURCES} ${GEN_HEADERS})
# Consumers include "idl/world.h"; the generated files include each other by bare name.
target_include_directories(swarm_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated ${GEN_DIR})
target_link_libraries(swarm_idl PUBLIC fastrtps fastcdr)
set_target_properties(swarm_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)

# view/: swarm-view, the live view. The scene (what the samples say, as Foxglove's message types) and the
# channels' schemas are a DDS-free library tested with made-up samples; the WebSocket server (websocketpp on
# standalone asio, Debian's packages) and the DDS link are the node; main parses the flags.
skyswarm_library(swarm_view_model
  SOURCES scene_model.cpp channel_schemas.cpp spool_dir.cpp
  DEPS swarm_idl swarm_common nlohmann_json::nlohmann_json Eigen3::Eigen)

skyswarm_library(swarm_view_node
  SOURCES foxglove_server.cpp view_link.cpp recording_player.cpp
  DEPS swarm_view_model swarm_spy_node swarm_record swarm_dds swarm_common spdlog::spdlog)
target_compile_definitions(swarm_view_node PRIVATE ASIO_STANDALONE)

skyswarm_executable(swarm-view SOURCES main.cpp DEPS swarm_view_node swarm_dds swarm_common CLI11::CLI11)

# The page, with three.js from node_modules (scripts/install-deps: npm ci against package-lock.json), in
# share/skyswarm/view/ of the build tree and of an install. Without node_modules the page's folder has no
# three.js and swarm-view says so (the Foxglove protocol works regardless).
set(SKYSWARM_VIEW_DIR ${CMAKE_BINARY_DIR}/share/skyswarm/view)
set(view_files index.html view.js)
set(view_copies)
foreach(f ${view_files})
  add_custom_command(OUTPUT ${SKYSWARM_VIEW_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/web/${f} ${SKYSWARM_VIEW_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/${f})
  list(APPEND view_copies ${SKYSWARM_VIEW_DIR}/${f})
  install(FILES web/${f} DESTINATION share/skyswarm/view)
endforeach()
set(three_dir ${CMAKE_SOURCE_DIR}/node_modules/three)
set(three_files build/three.module.js build/three.core.js examples/jsm/controls/OrbitControls.js)
if(EXISTS ${three_dir}/build/three.module.js)
  foreach(f ${three_files})
    get_filename_component(name ${f} NAME)
    add_custom_command(OUTPUT ${SKYSWARM_VIEW_DIR}/three/${name}
      COMMAND ${CMAKE_COMMAND} -E copy_if_different ${three_dir}/${f} ${SKYSWARM_VIEW_DIR}/three/${name}
      DEPENDS ${three_dir}/${f})
    list(APPEND view_copies ${SKYSWARM_VIEW_DIR}/three/${name})
    install(FILES ${three_dir}/${f} DESTINATION share/skyswarm/view/three)
  endforeach()
else()
  message(STATUS "three.js not in node_modules (scripts/install-deps installs it): swarm-view serves no page")
endif()
add_custom_target(skyswarm_view_page ALL DEPENDS ${view_copies})

find_package(GTest REQUIRED)
include(GoogleTest)

# Test helpers: a private DDS domain per test process, paths of test data.
skyswarm_library(swarm_test_support
  SOURCES support/test_domain.cpp support/mission_runner.cpp
  DEPS swarm_common swarm_dds nlohmann_json::nlohmann_json GTest::gtest)
target_compile_definitions(swarm_test_support PUBLIC
  SKYSWARM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  SKYSWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  SKYSWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# skyswarm_test(name SOURCES ... DEPS ... LABELS ... [TIMEOUT s] [MISSION] [REALTIME filter]): one GoogleTest
# executable, each TEST its own ctest entry (default timeout 300 s). MISSION: its tests fly whole missions
# (implied by the labels process, netns and security). REALTIME: the tests matching this GoogleTest filter
# (e.g. "Suite.A:Suite.B*") fly in realtime and get the label realtime too (scripts/swarm test --under-load).
# Every unit test executable is also a dependency of skyswarm_unit_tests (the sanitizer build builds only those).
add_custom_target(skyswarm_unit_tests)
# skyswarm_discover(name filter labels timeout [properties...]): the tests of `name` that match the GoogleTest
# filter (all for ""), each with these labels, timeout and properties.
function(skyswarm_discover name filter labels timeout)
  get_property(n GLOBAL PROPERTY skyswarm_discoveries)
  math(EXPR n "${n} + 1")
  set_property(GLOBAL PROPERTY skyswarm_discoveries ${n})
  set(list_var skyswarm_tests_${n})
  set(filter_args)
  if(filter)
    set(filter_args TEST_FILTER "${filter}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 ${filter_args} TEST_LIST ${list_var}
    PROPERTIES TIMEOUT ${timeout} ${ARGN})
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels_${n}.cmake")
  file(WRITE "${script}" "foreach(t IN LISTS ${list_var})\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${labels}\")\nendforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
endfunction()
function(skyswarm_test name)
  cmake_parse_arguments(ARG "MISSION" "TIMEOUT;REALTIME" "SOURCES;DEPS;LABELS" ${ARGN})
  skyswarm_executable(${name} SOURCES ${ARG_SOURCES} DEPS ${ARG_DEPS} swarm_test_support GTest::gtest_main)
  if("unit" IN_LIST ARG_LABELS)
    add_dependencies(skyswarm_unit_tests ${name})
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  # Whole missions run one at a time: on two cores, two realtime missions side by side starve each other
  # (a vehicle whose agent cannot answer for 0.5 s of sim time goes to failsafe, as on hardware), and a
  # mission beside a fault or security test makes that test's timing the neighbour's. An image build takes both
  # cores: nothing runs beside it. The rest (unit, dds, fuzz) starts no world and no agent: it tolerates a
  # mission beside it, and its timing margins are seconds (dds) or it has none (unit, fuzz).
  set(lock)
  if("docker" IN_LIST ARG_LABELS)
    set(lock RUN_SERIAL TRUE)
  elseif(ARG_MISSION OR "process" IN_LIST ARG_LABELS OR "netns" IN_LIST ARG_LABELS OR "security" IN_LIST ARG_LABELS)
    set(lock RESOURCE_LOCK mission)
  endif()
  # Labels go on after discovery, from the list of tests it found: the properties handed to discovery are
  # flattened into one list, so a test could not have two labels that way.
  if(ARG_REALTIME)
    skyswarm_discover(${name} "-${ARG_REALTIME}" "${ARG_LABELS}" ${ARG_TIMEOUT} ${lock})
    skyswarm_discover(${name} "${ARG_REALTIME}" "${ARG_LABELS};realtime" ${ARG_TIMEOUT} ${lock})
  else()
    skyswarm_discover(${name} "" "${ARG_LABELS}" ${ARG_TIMEOUT} ${lock})
  endif()
endfunction()

skyswarm_test(test_scenario SOURCES common/test_scenario.cpp DEPS swarm_common LABELS unit)
skyswarm_test(test_config SOURCES common/test_config.cpp DEPS swarm_common LABELS unit)
skyswarm_test(test_idl_roundtrip SOURCES common/test_idl_roundtrip.cpp DEPS swarm_dds LABELS unit)
skyswarm_test(test_timing_stats SOURCES common/test_timing_stats.cpp DEPS swarm_common LABELS unit)
skyswarm_test(test_wakeup SOURCES common/test_wakeup.cpp DEPS swarm_common LABELS unit)
skyswarm_test(test_mcap SOURCES common/test_mcap.cpp DEPS swarm_record LABELS unit)
skyswarm_test(test_bspline SOURCES common/test_bspline.cpp DEPS swarm_common LABELS unit)
skyswarm_test(test_shm_ports SOURCES common/test_shm_ports.cpp DEPS swarm_dds LABELS unit)
skyswarm_test(test_dds SOURCES common/test_dds.cpp DEPS swarm_dds LABELS dds)

# The second process of the DDS tests.
skyswarm_executable(swarm_test_peer SOURCES common/dds_peer.cpp DEPS swarm_dds swarm_test_support)
add_dependencies(test_dds swarm_test_peer)
# DDS Security: credentials from scripts/make-certs, in-process participants and a secure mission.
skyswarm_test(test_security SOURCES common/test_security.cpp DEPS swarm_dds LABELS security)
add_dependencies(test_security swarm-launch swarm-world swarm-agent swarm_test_peer)

skyswarm_test(test_physics SOURCES simulator/test_physics.cpp DEPS swarm_sim LABELS unit)
skyswarm_test(test_ground_truth_log SOURCES simulator/test_ground_truth_log.cpp DEPS swarm_sim LABELS unit)
skyswarm_test(test_world_core SOURCES simulator/test_world_core.cpp DEPS swarm_world_core LABELS unit)
skyswarm_test(test_lidar SOURCES simulator/test_lidar.cpp DEPS swarm_sim LABELS unit)
skyswarm_test(test_shortest_path SOURCES simulator/test_shortest_path.cpp DEPS swarm_sim LABELS unit)

# The agent's DDS boundary against a world and peers played in the test process.
skyswarm_test(test_agent_link SOURCES agent/test_agent_link.cpp DEPS swarm_agent_node LABELS dds)

# The world's process-level tests: swarm-world with scripted agents over DDS.
skyswarm_executable(swarm_scripted_agent SOURCES simulator/scripted_agent.cpp
  DEPS swarm_agent_node swarm_control swarm_common CLI11::CLI11)
skyswarm_test(test_world_process SOURCES simulator/test_world_process.cpp DEPS swarm_common LABELS process
  REALTIME "WorldProcess.*Realtime*")
add_dependencies(test_world_process swarm-world swarm_scripted_agent)
add_subdirectory(bench)
skyswarm_test(test_controller SOURCES agent/test_controller.cpp DEPS swarm_control swarm_sim LABELS unit)
skyswarm_test(test_latency_predictor SOURCES agent/test_latency_predictor.cpp DEPS swarm_agent_control swarm_sim LABELS unit)
skyswarm_test(test_mission_fsm SOURCES agent/test_mission_fsm.cpp DEPS swarm_mission LABELS unit)
skyswarm_test(test_mapping SOURCES agent/test_mapping.cpp DEPS swarm_mapping swarm_sim LABELS unit)
skyswarm_test(test_front_end SOURCES agent/test_front_end.cpp DEPS swarm_front_end LABELS unit)
skyswarm_test(test_launch_process SOURCES agent/test_launch_process.cpp DEPS swarm_dds swarm_common swarm_mapping
  LABELS process
  REALTIME "Launch.RealtimeModeFliesTheReferences")
add_dependencies(test_launch_process swarm-launch swarm-world swarm-agent)
add_subdirectory(interop)
skyswarm_test(test_min_snap SOURCES agent/test_min_snap.cpp DEPS swarm_back_end LABELS unit)
skyswarm_test(test_back_end SOURCES agent/test_back_end.cpp DEPS swarm_back_end swarm_mapping LABELS unit)
skyswarm_test(test_receding_horizon SOURCES agent/test_receding_horizon.cpp DEPS swarm_back_end LABELS unit)
skyswarm_test(test_agent_planner SOURCES agent/test_agent_planner.cpp DEPS swarm_planning LABELS unit)
skyswarm_test(test_missions SOURCES agent/test_missions.cpp DEPS swarm_front_end swarm_dds swarm_common LABELS process
  REALTIME "Missions.*Realtime")
add_dependencies(test_missions swarm-launch swarm-world swarm-agent)
skyswarm_library(swarm_test_in_process SOURCES support/in_process_mission.cpp DEPS swarm_agent_samples swarm_agent_core swarm_world_core)
skyswarm_test(test_agent_core SOURCES agent/test_agent_core.cpp DEPS swarm_test_in_process LABELS unit)
find_package(ompl REQUIRED)
skyswarm_library(swarm_test_ompl SOURCES support/ompl_reference.cpp DEPS swarm_front_end ${OMPL_LIBRARIES})
target_include_directories(swarm_test_ompl SYSTEM PUBLIC ${OMPL_INCLUDE_DIRS})
add_subdirectory(results)
skyswarm_test(test_peer_samples SOURCES agent/test_peer_samples.cpp DEPS swarm_agent_samples LABELS unit)
skyswarm_test(test_tick_barrier SOURCES agent/test_tick_barrier.cpp DEPS swarm_agent_samples LABELS unit)
skyswarm_test(test_link_watch SOURCES agent/test_link_watch.cpp DEPS swarm_agent_node LABELS unit)
skyswarm_test(test_sample_checks SOURCES agent/test_sample_checks.cpp DEPS swarm_agent_samples LABELS unit)
add_subdirectory(fuzz)
skyswarm_test(test_determinism SOURCES agent/test_determinism.cpp DEPS swarm_test_in_process swarm_common LABELS process)
add_dependencies(test_determinism swarm-world swarm-agent)
add_subdirectory(spy)
skyswarm_test(test_install SOURCES agent/test_install.cpp DEPS swarm_common nlohmann_json::nlohmann_json LABELS process)
target_compile_definitions(test_install PRIVATE SKYSWARM_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(test_install swarm-world swarm-agent swarm-launch swarm-spy skyswarm_share)
# Separate hosts as network namespaces (root, iproute2): label netns, run by CI with everything but the soak.
skyswarm_test(test_hosts SOURCES agent/test_hosts.cpp DEPS swarm_common nlohmann_json::nlohmann_json LABELS netns
  REALTIME "*HostsLink*")
# netem's delay and loss in user space (this kernel has no netem): NFQUEUE, libnetfilter_queue.
find_package(PkgConfig REQUIRED)
pkg_check_modules(NETFILTER_QUEUE REQUIRED IMPORTED_TARGET libnetfilter_queue)
skyswarm_executable(swarm_link_shaper SOURCES support/link_shaper.cpp DEPS PkgConfig::NETFILTER_QUEUE CLI11::CLI11)
add_dependencies(test_hosts swarm-world swarm-agent skyswarm_share swarm_link_shaper)

# Containers (deploy/): the compose generator, and the image built and a mission flown with docker compose
# (label docker: root; installs and starts the engine when none answers; about 15 minutes, alone).
skyswarm_test(test_compose SOURCES deploy/test_compose.cpp DEPS swarm_common LABELS process)
add_dependencies(test_compose swarm-world skyswarm_share)
skyswarm_test(test_docker SOURCES deploy/test_docker.cpp DEPS swarm_common nlohmann_json::nlohmann_json
  LABELS docker TIMEOUT 3000)
add_dependencies(test_docker swarm-world skyswarm_share)
# The runtime stage's package list where no engine runs (label runtime-root: root, Debian's archive): the root
# is made (a few minutes, kept in build/runtime-root) beside other tests, then head-on-2 flies in it under the
# mission lock.
skyswarm_executable(test_runtime_root SOURCES deploy/test_runtime_root.cpp
  DEPS swarm_common nlohmann_json::nlohmann_json swarm_test_support GTest::gtest_main)
target_compile_definitions(test_runtime_root PRIVATE SKYSWARM_BUILD_DIR="${CMAKE_BINARY_DIR}")
skyswarm_discover(test_runtime_root "RuntimeRoot.ItsRootIsMade*" "runtime-root" 1800 FIXTURES_SETUP runtime_root)
skyswarm_discover(test_runtime_root "RuntimeRoot.HeadOn2*" "runtime-root" 600
  FIXTURES_REQUIRED runtime_root RESOURCE_LOCK mission)
add_dependencies(test_runtime_root swarm-world swarm-agent swarm-launch swarm-spy swarm-view skyswarm_share)
# Fault tests: a process killed, frozen or silent mid-mission; the rest of the swarm stays safe.
skyswarm_test(test_faults SOURCES agent/test_faults.cpp DEPS swarm_common nlohmann_json::nlohmann_json LABELS process faults
  REALTIME "*DownAtTheCrossing*:*Faults/Restart.*:*Faults/LateFailsafe.*:*WorldRestart*/realtime")
add_dependencies(test_faults swarm-world swarm-agent)
# What the sanitizer build flies besides the unit tests (scripts/swarm sanitize): the DDS boundary, security,
# forest-3 in-process and over DDS, and the fault set, with sanitized processes.
add_custom_target(skyswarm_sanitized_missions)
add_dependencies(skyswarm_sanitized_missions skyswarm_share test_dds test_agent_link test_security test_faults test_determinism)
# The live view (view/): its scene and schemas without DDS; then whole missions watched by Foxglove's reference
# client (Node) and by the page in headless Chromium (label view: needs node_modules from scripts/install-deps).
skyswarm_test(test_scene_model SOURCES view/test_scene_model.cpp DEPS swarm_view_model LABELS unit)
skyswarm_test(test_spool_dir SOURCES view/test_spool_dir.cpp DEPS swarm_view_model LABELS unit)
find_package(PNG REQUIRED)
skyswarm_test(test_view SOURCES view/test_view.cpp DEPS swarm_common nlohmann_json::nlohmann_json PNG::PNG
  LABELS process view REALTIME "*ThePageInChromium*")
add_dependencies(test_view swarm-world swarm-agent swarm-view swarm-spy swarm-launch skyswarm_view_page)
# Recording (swarm-spy record, swarm-launch --record): whole missions recorded, read back by the project's
# reader and by the format's own TypeScript reader (label view: needs node_modules from scripts/install-deps).
skyswarm_test(test_record SOURCES record/test_record.cpp DEPS swarm_test_support swarm_record swarm_spy_model swarm_dds
  LABELS process view)
add_dependencies(test_record swarm-world swarm-agent swarm-spy swarm-launch)
# Offline replay (swarm-agent --replay): a recorded lockstep mission re-run agent by agent, byte for byte.
skyswarm_test(test_replay SOURCES record/test_replay.cpp DEPS swarm_test_support swarm_record swarm_dds
  LABELS process)
add_dependencies(test_replay swarm-world swarm-agent swarm-spy swarm-launch)
# The soak (scripts/swarm soak [MINUTES]; label soak, never in CI): random missions with random faults.
skyswarm_executable(swarm_soak SOURCES soak/soak.cpp DEPS swarm_test_support swarm_common CLI11::CLI11)
add_dependencies(swarm_soak swarm-world swarm-agent)
add_test(NAME Soak.RandomMissionsWithRandomFaults COMMAND swarm_soak --minutes 30)
set_tests_properties(Soak.RandomMissionsWithRandomFaults PROPERTIES LABELS soak TIMEOUT 2400 RESOURCE_LOCK mission)

include(GoogleTest)

# uavmec_add_test(NAME SOURCES a.cc b.cc LIBS x y [LABELS l] [FILTER gtest-filter] [TIMEOUT s]
#                 [COST c]): one GoogleTest binary in bin/, each TEST a ctest case (FILTER keeps
# helper entry points, such as the child half of a cross-process test, out of ctest). COST, for a
# binary of long tests, makes ctest start them first on a machine with no timings of its own
# (a fresh CI clone), instead of leaving them as a tail that runs alone.
function(uavmec_add_test name)
  cmake_parse_arguments(T "" "FILTER;TIMEOUT;COST" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  if(NOT T_FILTER)
    set(T_FILTER "*")
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${T_FILTER}"
                       PROPERTIES TIMEOUT ${T_TIMEOUT})
  # gtest_discover_tests flattens its PROPERTIES ("LABELS a;b" would set a property "b"), so
  # labels and cost are set by a script that runs after the discovered tests are defined.
  set(properties "")
  if(T_LABELS)
    string(APPEND properties " LABELS \"${T_LABELS}\"")
  endif()
  if(T_COST)
    string(APPEND properties " COST ${T_COST}")
  endif()
  if(properties)
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${name}_properties.cmake
         "foreach(t \${${name}_TESTS})\n  set_tests_properties(\"\${t}\" PROPERTIES${properties})\nendforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
                 ${CMAKE_CURRENT_BINARY_DIR}/${name}_properties.cmake)
  endif()
endfunction()

uavmec_add_test(sim_test SOURCES sim/physics_test.cc sim/sub_area_test.cc sim/world_test.cc
                                 sim/heuristic_policies_test.cc sim/expert_reward_allocation_test.cc
                                 sim/expert_lookahead_test.cc
                LIBS uavmec_sim uavmec_config)
uavmec_add_test(config_test SOURCES config/config_test.cc LIBS uavmec_config)
target_compile_definitions(config_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
uavmec_add_test(eval_test SOURCES eval/eval_test.cc eval/compare_test.cc
                LIBS uavmec_evaluation nlohmann_json::nlohmann_json)
uavmec_add_test(tools_test SOURCES tools/compare_steps_test.cc LIBS uavmec_compare_lib)

if(UAVMEC_BUILD_BENCHMARKS)
  add_executable(uavmec_bench_sim bench/sim_bench.cc)
  target_link_libraries(uavmec_bench_sim PRIVATE uavmec_sim uavmec_config benchmark::benchmark)
endif()

uavmec_add_test(monitor_test SOURCES monitor/monitor_test.cc LIBS uavmec_monitor_lib)
uavmec_add_test(process_test SOURCES process/process_test.cc LIBS uavmec_process CLI11::CLI11)
uavmec_add_test(learner_test SOURCES learner/fragment_sequence_test.cc learner/floor_report_test.cc
                LIBS uavmec_learner_lib nlohmann_json::nlohmann_json)
uavmec_add_test(rollout_worker_test SOURCES rollout_worker/position_exchange_test.cc
                                           rollout_worker/weights_follower_test.cc
                                           rollout_worker/batch_schedule_test.cc
                                           rollout_worker/worker_loop_test.cc
                LIBS uavmec_worker_loop)

# The worker's DDS links over loopback: who receives what, counted at the reader.
uavmec_add_test(rollout_worker_dds_test SOURCES rollout_worker/dds_links_test.cc
                LIBS uavmec_worker_lib LABELS "dds")
target_compile_definitions(rollout_worker_dds_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

foreach(part nn rl transport integration)
  add_subdirectory(${part})
endforeach()
# Fast DDS reading a run tests the profiles and QoS, not our code paths (the run's processes are
# the integration tests'), so the sanitizer build, which leaves out the slow tests, leaves it out.
if(UAVMEC_BUILD_SLOW_TESTS)
  add_subdirectory(interop)
endif()

if(UAVMEC_BUILD_BENCHMARKS)
  add_executable(uavmec_bench_learner bench/learner_bench.cc)
  target_link_libraries(uavmec_bench_learner PRIVATE uavmec_rl benchmark::benchmark)
endif()

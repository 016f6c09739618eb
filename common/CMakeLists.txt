# common/: the libraries every process links. Concerns are kept apart, with no cycles:
#   base      header-only: RNG, the monotonic clock
#   process   exit codes, stop signals, log set-up and the main wrapper of every binary
#   sim       the simulator and the heuristic policies (knows nothing of DDS, protobuf or networks)
#   config    RunConfig loading and validation (protobuf -> sim::SimParams)
#   nn        MLPs, optimisers, distributions (knows nothing else)
#   rl        algorithms: GAE, PPO, GAIL, the learner core (uses nn)
#   transport DDS wrappers (knows the idl types)
#   eval      evaluation reports, traces and plots (uses sim, config)
add_library(uavmec_base INTERFACE)
target_include_directories(uavmec_base INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

add_library(uavmec_process STATIC process/process.cc process/wait_policy.cc)
target_include_directories(uavmec_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uavmec_process PUBLIC spdlog::spdlog uavmec_base)

add_library(uavmec_sim STATIC
  sim/physics.cc sim/layout.cc sim/sub_area.cc sim/world.cc sim/heuristic_policies.cc)
target_include_directories(uavmec_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(uavmec_sim PUBLIC uavmec_base)
uavmec_hot_code(uavmec_sim)

add_library(uavmec_config STATIC config/config.cc)
target_link_libraries(uavmec_config PUBLIC uavmec_sim uavmec_proto)

add_library(uavmec_evaluation STATIC eval/evaluator.cc eval/report.cc eval/trace.cc eval/plot.cc
  eval/stats.cc eval/claims.cc eval/csv.cc)
target_link_libraries(uavmec_evaluation PUBLIC uavmec_sim uavmec_config Boost::boost)

add_subdirectory(nn)
add_subdirectory(rl)
add_subdirectory(transport)

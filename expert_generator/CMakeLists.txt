# The expert generator: the heuristic Expert's samples for the learner's expert buffer.
add_library(uavmec_expert_lib STATIC expert_generator.cc)
target_include_directories(uavmec_expert_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(uavmec_expert_lib PUBLIC uavmec_transport uavmec_rl uavmec_config)

add_executable(uavmec_expert expert_main.cc)
target_link_libraries(uavmec_expert PRIVATE uavmec_expert_lib CLI11::CLI11)

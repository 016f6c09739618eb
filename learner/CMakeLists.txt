add_executable(uavmec_eval eval_main.cc)
target_link_libraries(uavmec_eval PRIVATE uavmec_evaluation CLI11::CLI11)

add_executable(uavmec_expert expert_main.cc)
target_link_libraries(uavmec_expert PRIVATE uavmec_transport uavmec_config CLI11::CLI11)

# DDS transport: RAII over Cyclone DDS entities, QoS profiles, typed readers and writers over the
# idlc-generated topic types, validation helpers for inbound samples, and what the processes that
# join a run share (run_member: RunInfo and the config check, the learner's liveness, signals).
add_library(uavmec_transport STATIC
  check.cc contest.cc convert.cc entity.cc ownership.cc qos.cc validate.cc run_member.cc)
target_include_directories(uavmec_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(uavmec_transport PUBLIC uavmec_idl uavmec_process CycloneDDS::ddsc spdlog::spdlog)
# convert.h maps the rl data types (rl::Trajectory, ...) to the topic types.
target_link_libraries(uavmec_transport PUBLIC uavmec_rl uavmec_config)

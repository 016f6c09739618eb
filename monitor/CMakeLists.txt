# uavmec_monitor: list, status and echo of uavmec runs, a read-only DDS participant.
add_library(uavmec_monitor_lib STATIC discovery.cc status_board.cc sample_json.cc)
target_include_directories(uavmec_monitor_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(uavmec_monitor_lib PUBLIC uavmec_transport nlohmann_json::nlohmann_json)

add_executable(uavmec_monitor monitor_main.cc)
target_link_libraries(uavmec_monitor PRIVATE uavmec_monitor_lib CLI11::CLI11)

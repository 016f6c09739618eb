# The rollout worker: one process per UAV of a world.
add_library(uavmec_worker_lib STATIC worker.cc position_exchange.cc weights_follower.cc)
target_include_directories(uavmec_worker_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(uavmec_worker_lib PUBLIC uavmec_transport uavmec_rl uavmec_config)

add_executable(uavmec_worker worker_main.cc)
target_link_libraries(uavmec_worker PRIVATE uavmec_worker_lib CLI11::CLI11)

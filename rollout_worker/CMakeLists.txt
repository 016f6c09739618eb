# The rollout worker: one process per UAV of a world.
# The batch loop and what it is made of, without the transport: linking it needs no DDS, which is
# what lets the unit tests drive it through fakes.
add_library(uavmec_worker_loop STATIC worker.cc position_exchange.cc weights_follower.cc)
target_include_directories(uavmec_worker_loop PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(uavmec_worker_loop PUBLIC uavmec_rl uavmec_config uavmec_process)

# The loop's links over DDS and joining a run.
add_library(uavmec_worker_lib STATIC dds_links.cc run_worker.cc)
target_link_libraries(uavmec_worker_lib PUBLIC uavmec_worker_loop uavmec_transport)

add_executable(uavmec_worker worker_main.cc)
target_link_libraries(uavmec_worker PRIVATE uavmec_worker_lib CLI11::CLI11)

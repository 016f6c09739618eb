find_package(ZLIB REQUIRED)
add_library(uavmec_rl STATIC trajectory.cc actor.cc algorithm.cc ppo.cc gail.cc dppoil.cc mappo.cc
                             replay.cc off_policy.cc ddpg.cc maddpg.cc
                             learner_core.cc checkpoint_state.cc checkpoint_io.cc rollout.cc flop_model.cc
                             metrics.cc)
target_include_directories(uavmec_rl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(uavmec_rl PUBLIC uavmec_nn uavmec_config uavmec_sim ZLIB::ZLIB Threads::Threads)
uavmec_hot_code(uavmec_rl)

add_executable(uavmec_eval eval_main.cc)
target_link_libraries(uavmec_eval PRIVATE uavmec_evaluation uavmec_rl uavmec_process CLI11::CLI11)

add_library(uavmec_learner_lib STATIC run_driver.cc inprocess.cc dds_learner.cc)
target_include_directories(uavmec_learner_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(uavmec_learner_lib PUBLIC uavmec_rl uavmec_transport uavmec_evaluation)

add_executable(uavmec_learner learner_main.cc)
target_link_libraries(uavmec_learner PRIVATE uavmec_learner_lib CLI11::CLI11)

add_executable(uavmec_plot plot_main.cc)
target_link_libraries(uavmec_plot PRIVATE uavmec_evaluation uavmec_process CLI11::CLI11)

# The comparison of methods behind deploy/reproduce.sh (it also reads checkpoints for the resume).
add_executable(uavmec_compare compare_main.cc)
target_link_libraries(uavmec_compare PRIVATE uavmec_evaluation uavmec_rl uavmec_process CLI11::CLI11
                                             nlohmann_json::nlohmann_json)

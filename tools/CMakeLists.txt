# tools/: the analysis binaries. They read what a run wrote (checkpoints, metrics.csv, reports,
# traces) and evaluate on in-process worlds; none of them speaks DDS or trains.
add_executable(uavmec_eval eval_main.cc)
target_link_libraries(uavmec_eval PRIVATE uavmec_evaluation uavmec_rl uavmec_process CLI11::CLI11)

add_executable(uavmec_plot plot_main.cc)
target_link_libraries(uavmec_plot PRIVATE uavmec_evaluation uavmec_process CLI11::CLI11)

# The comparison of methods behind deploy/reproduce.sh (it also reads checkpoints for the resume).
add_executable(uavmec_compare compare_main.cc)
target_link_libraries(uavmec_compare PRIVATE uavmec_evaluation uavmec_rl uavmec_process CLI11::CLI11
                                             nlohmann_json::nlohmann_json)

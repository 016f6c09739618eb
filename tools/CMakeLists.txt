# tools/: the analysis binaries. They read what a run wrote (checkpoints, metrics.csv, reports,
# traces) and evaluate on in-process worlds; none of them speaks DDS or trains.
add_executable(uavmec_eval eval_main.cc)
target_link_libraries(uavmec_eval PRIVATE uavmec_evaluation uavmec_rl uavmec_process CLI11::CLI11
                      nlohmann_json::nlohmann_json)

add_executable(uavmec_plot plot_main.cc)
target_link_libraries(uavmec_plot PRIVATE uavmec_evaluation uavmec_process CLI11::CLI11)

# The comparison of methods behind deploy/reproduce.sh: a library so that tests/tools reaches its
# read, aggregate and write steps without the binary; the binary adds the command line and the
# checkpoint reading of the resume check.
add_library(uavmec_compare_lib STATIC compare.cc)
target_include_directories(uavmec_compare_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(uavmec_compare_lib PUBLIC uavmec_evaluation PRIVATE nlohmann_json::nlohmann_json)

add_executable(uavmec_compare compare_main.cc)
target_link_libraries(uavmec_compare PRIVATE uavmec_compare_lib uavmec_rl uavmec_process CLI11::CLI11)

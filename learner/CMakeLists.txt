add_library(uavmec_learner_lib STATIC run_driver.cc floor_report.cc inprocess.cc dds_learner.cc)
target_include_directories(uavmec_learner_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(uavmec_learner_lib PUBLIC uavmec_rl uavmec_transport uavmec_evaluation)

add_executable(uavmec_learner learner_main.cc)
target_link_libraries(uavmec_learner PRIVATE uavmec_learner_lib CLI11::CLI11)

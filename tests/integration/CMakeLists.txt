# Real processes over real DDS (loopback profile). Each test starts its own learner and workers.
uavmec_add_test(integration_test SOURCES integration_test.cc
                LIBS uavmec_learner_lib nlohmann_json::nlohmann_json LABELS "integration;dds"
                TIMEOUT 150)
target_compile_definitions(integration_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           UAVMEC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(integration_test uavmec_learner uavmec_worker uavmec_expert)

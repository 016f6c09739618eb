uavmec_add_test(transport_test SOURCES transport_test.cc validate_test.cc validate_table_test.cc convert_test.cc
                mutation_pins_test.cc
                LIBS uavmec_transport
                LABELS dds FILTER "-CrossProcessChild.*")
# The tests point CYCLONEDDS_URI at the repository's deploy/dds profiles.
target_compile_definitions(transport_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

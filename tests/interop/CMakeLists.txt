# A run read by another vendor's DDS (docs/interop.md): uavmec_fastdds_subscriber is built with
# eProsima Fast DDS from the unmodified idl/uavmec.idl, its types generated here by fastddsgen
# (nothing generated is committed), and links nothing of ours. A machine without Fast DDS stops
# here, naming the packages, rather than skipping the test (deploy/setup.sh installs them).
find_package(fastcdr QUIET)
find_package(fastrtps QUIET)
find_program(UAVMEC_FASTDDSGEN fastddsgen)
if(NOT fastrtps_FOUND OR NOT fastcdr_FOUND OR NOT UAVMEC_FASTDDSGEN)
  message(FATAL_ERROR "tests/interop needs eProsima Fast DDS and its type generator (Debian "
                      "packages libfastrtps-dev and fastddsgen); deploy/setup.sh installs them")
endif()

# -typeobject: the type objects too, which the subscriber announces only when asked to
# (--announce-type-information, the failing case the test keeps in view).
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen)
set(gen_sources ${gen_dir}/uavmec.cxx ${gen_dir}/uavmecPubSubTypes.cxx
                ${gen_dir}/uavmecTypeObject.cxx)
add_custom_command(
  OUTPUT ${gen_sources} ${gen_dir}/uavmec.h ${gen_dir}/uavmecPubSubTypes.h
         ${gen_dir}/uavmecTypeObject.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${UAVMEC_FASTDDSGEN} -typeobject -replace -d ${gen_dir}
          ${PROJECT_SOURCE_DIR}/idl/uavmec.idl
  DEPENDS ${PROJECT_SOURCE_DIR}/idl/uavmec.idl
  COMMENT "fastddsgen: Fast DDS types of idl/uavmec.idl"
  VERBATIM)

add_executable(uavmec_fastdds_subscriber fastdds_subscriber.cc ${gen_sources})
target_include_directories(uavmec_fastdds_subscriber PRIVATE ${gen_dir})
target_link_libraries(uavmec_fastdds_subscriber PRIVATE fastrtps fastcdr
                                                        nlohmann_json::nlohmann_json)
# The generated code is eProsima's, not ours: its warnings are not ours to fix, and the one
# error of fastddsgen 2.3.0 is mended by a force-included header (fastddsgen_scope.h).
set_source_files_properties(
  ${gen_sources} PROPERTIES COMPILE_OPTIONS
                            "-w;-include;${CMAKE_CURRENT_SOURCE_DIR}/fastddsgen_scope.h")

# The subscriber and a real run (learner, expert, four workers over loopback.xml), values checked
# against the run's summary and checkpoint (docs/interop.md).
uavmec_add_test(fastdds_interop_test SOURCES fastdds_interop_test.cc
                LIBS uavmec_transport nlohmann_json::nlohmann_json
                LABELS "integration;dds;interop;slow" TIMEOUT 240)
target_include_directories(fastdds_interop_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
target_compile_definitions(fastdds_interop_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           UAVMEC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(fastdds_interop_test uavmec_learner uavmec_worker uavmec_expert
                 uavmec_fastdds_subscriber)

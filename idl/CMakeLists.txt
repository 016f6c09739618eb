# Run config and checkpoint schemas (protobuf).
add_library(uavmec_proto STATIC config.proto checkpoint.proto)
target_link_libraries(uavmec_proto PUBLIC protobuf::libprotobuf)
target_include_directories(uavmec_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET uavmec_proto IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
# Generated code is not ours to keep -Wextra clean.
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/config.pb.cc ${CMAKE_CURRENT_BINARY_DIR}/checkpoint.pb.cc
                            PROPERTIES COMPILE_OPTIONS -w)

# DDS topic types (Cyclone idlc); type information is embedded so DDS tools can decode them.
idlc_generate(TARGET uavmec_idl FILES uavmec.idl WARNINGS no-implicit-extensibility)

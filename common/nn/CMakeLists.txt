# uavmec_nn: MLPs, optimisers, distributions and normalisers. Knows nothing of the simulator,
# DDS or protobuf.
add_library(uavmec_nn STATIC
  init.cc mlp.cc optimizer.cc distributions.cc special_functions.cc normalizer.cc gemm_rate.cc)
target_include_directories(uavmec_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(uavmec_nn PUBLIC Eigen3::Eigen uavmec_base)
uavmec_hot_code(uavmec_nn)

uavmec_add_test(nn_test
  SOURCES mlp_test.cc distributions_test.cc special_functions_test.cc optimizer_test.cc
          normalizer_test.cc
  LIBS uavmec_nn Boost::boost)

if(UAVMEC_BUILD_BENCHMARKS)
  add_executable(uavmec_bench_nn nn_bench.cc)
  target_link_libraries(uavmec_bench_nn PRIVATE uavmec_nn benchmark::benchmark)
endif()

# Eigen's allocation guard needs EIGEN_RUNTIME_NO_MALLOC and assertions in the nn code. Release
# builds the nn sources a second time that way; Sanitize has assertions on already, so there the
# whole build defines the guard (top-level CMakeLists.txt) and the test links the library itself,
# which spares the slowest double compile of the sanitizer pass.
if(CMAKE_BUILD_TYPE STREQUAL "Sanitize")
  uavmec_add_test(nn_no_malloc_test SOURCES no_malloc_test.cc LIBS uavmec_nn)
else()
  set(NN_SRC ${CMAKE_CURRENT_SOURCE_DIR}/../../common/nn)
  uavmec_add_test(nn_no_malloc_test
    SOURCES no_malloc_test.cc ${NN_SRC}/init.cc ${NN_SRC}/mlp.cc ${NN_SRC}/optimizer.cc
            ${NN_SRC}/distributions.cc ${NN_SRC}/special_functions.cc ${NN_SRC}/normalizer.cc
    LIBS Eigen3::Eigen uavmec_base)
  target_include_directories(nn_no_malloc_test PRIVATE ${NN_SRC}/..)
  target_compile_definitions(nn_no_malloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(nn_no_malloc_test PRIVATE -UNDEBUG)
endif()

cmake_minimum_required(VERSION 3.25)
project(uavmec VERSION 0.1.0 LANGUAGES C CXX)

# Build types: Release (default), Debug, and Sanitize (ASan + UBSan, what CI also runs).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Release, Debug or Sanitize" FORCE)
endif()

option(UAVMEC_NATIVE "Compile for this CPU's vector units (-march=native); ~4x on the GEMMs" ON)
option(UAVMEC_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
# The test binaries whose every test is labelled slow (the learning smoke test, the DDS Security
# runs): the sanitizer pass skips those tests, so its build can leave them out.
option(UAVMEC_BUILD_SLOW_TESTS "Build the test binaries that hold only slow tests" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_compile_options(-Wall -Wextra)
if(UAVMEC_NATIVE)
  add_compile_options(-march=native)
  # GCC 12.1-12.2's avx512fintrin.h trips -Wuninitialized / -Wmaybe-uninitialized on its own
  # _mm512_undefined_* placeholders wherever Eigen's AVX-512 kernels are inlined: compiler false
  # positives (fixed in GCC 12.3), reported at the inlining site so no pragma reaches them.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 12.3)
    add_compile_options(-Wno-uninitialized -Wno-maybe-uninitialized)
  endif()
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_C_FLAGS_RELEASE "-O3 -DNDEBUG")
# Sanitize compiles at -Og (most of its build time is GCC optimising instrumented code: the
# mains and tests compile ~1.5-2.5x faster than at -O1) except the numeric libraries the tests
# spend their time in, which uavmec_hot_code keeps at -O1.
set(UAVMEC_SAN_FLAGS "-Og -g1 -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer")
set(CMAKE_CXX_FLAGS_SANITIZE "${UAVMEC_SAN_FLAGS}")
set(CMAKE_C_FLAGS_SANITIZE "${UAVMEC_SAN_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined")
set(CMAKE_SHARED_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined")
function(uavmec_hot_code target)
  target_compile_options(${target} PRIVATE $<$<CONFIG:Sanitize>:-O1>)
endfunction()

# Per-UAV networks are updated on our own thread pool; Eigen's threading would fight it.
add_compile_definitions(EIGEN_DONT_PARALLELIZE)
# Sanitize: Eigen's allocation guard everywhere (it only checks a flag, which nn_no_malloc_test
# clears around the hot paths; see tests/nn/CMakeLists.txt).
if(CMAKE_BUILD_TYPE STREQUAL "Sanitize")
  add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CycloneDDS REQUIRED)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(nlohmann_json REQUIRED)
if(UAVMEC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

enable_testing()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(learner)
add_subdirectory(tools)
add_subdirectory(rollout_worker)
add_subdirectory(expert_generator)
add_subdirectory(monitor)
add_subdirectory(tests)

cmake_minimum_required(VERSION 3.18)
project(handvdb VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(HANDVDB_NATIVE "Optimise for the build machine's CPU (AVX2 + FMA, x86-64-v3)" ON)
option(HANDVDB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HANDVDB_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only, see docs/errors.md)" OFF)
option(HANDVDB_BENCH "Build handvdb-bench" ON)
# Unity build: each compiler run takes several source files, so that OpenVDB, Eigen, TBB and
# nlohmann-json are parsed once per batch instead of once per file (the build's largest cost,
# docs/performance.md "Build time"). File-local helpers must therefore have unique names within
# a target; `-DHANDVDB_UNITY=OFF` compiles file by file.
option(HANDVDB_UNITY "Compile each target in batches of source files (unity build)" ON)
if(HANDVDB_UNITY)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()

list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
find_package(TBB REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(GTest REQUIRED)

add_compile_options(-Wall -Wextra)
if(HANDVDB_NATIVE)
  add_compile_options(-march=x86-64-v3) # AVX2 + FMA
endif()
if(HANDVDB_SANITIZE)
  # Any UB report fails the run (no recovery); docs/errors.md lists the suppressions.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # Third-party header code left uninstrumented, each entry with its reason.
    add_compile_options(-fsanitize-ignorelist=${CMAKE_SOURCE_DIR}/tests/sanitizers/ignorelist.txt)
    # No FMA contraction, like GCC in ISO C++ mode: the same floating-point results as the Release
    # build, which the tests comparing against committed samples need.
    add_compile_options(-ffp-contract=off)
  endif()
endif()

# The library: one folder per module under src/, globbed so that a new concept is a new file pair.
file(GLOB_RECURSE HANDVDB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
add_library(handvdb_lib STATIC ${HANDVDB_SOURCES})
target_include_directories(handvdb_lib PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(handvdb_lib PUBLIC OpenVDB::openvdb TBB::tbb Eigen3::Eigen embree
                      nlohmann_json::nlohmann_json PNG::PNG)
target_compile_definitions(handvdb_lib PUBLIC HANDVDB_VERSION="${PROJECT_VERSION}")

# The command line: thin, one file per subcommand.
file(GLOB HANDVDB_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/handvdb/*.cpp)
add_executable(handvdb ${HANDVDB_CLI_SOURCES})
target_link_libraries(handvdb PRIVATE handvdb_lib CLI11::CLI11)

if(HANDVDB_BENCH)
  file(GLOB HANDVDB_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/bench/*.cpp)
  add_executable(handvdb-bench ${HANDVDB_BENCH_SOURCES})
  target_link_libraries(handvdb-bench PRIVATE handvdb_lib CLI11::CLI11)
  target_compile_definitions(handvdb-bench PRIVATE HANDVDB_BENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

enable_testing()
file(GLOB HANDVDB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
add_executable(handvdb_tests ${HANDVDB_TEST_SOURCES})
target_link_libraries(handvdb_tests PRIVATE handvdb_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(handvdb_tests PRIVATE
  HANDVDB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  HANDVDB_DEFAULT_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data/myohand"
  HANDVDB_CLI="$<TARGET_FILE:handvdb>")
add_dependencies(handvdb_tests handvdb)
include(GoogleTest)
if(HANDVDB_SANITIZE)
  # Under the sanitizers the suite runs as a few processes, each taking every Nth test (GoogleTest
  # sharding), instead of one process per test: what a test file builds once per process (a rig,
  # an anatomy) is then built once per shard, not once per test, and ASan makes each build about
  # ten times slower (docs/errors.md, "Sanitizers").
  set(HANDVDB_TEST_SHARDS 6 CACHE STRING "Processes the sanitized suite is split into")
  math(EXPR lastShard "${HANDVDB_TEST_SHARDS} - 1")
  foreach(shard RANGE ${lastShard})
    add_test(NAME handvdb_tests_shard_${shard} COMMAND handvdb_tests)
    set_tests_properties(handvdb_tests_shard_${shard} PROPERTIES TIMEOUT 2400 ENVIRONMENT
      "GTEST_TOTAL_SHARDS=${HANDVDB_TEST_SHARDS};GTEST_SHARD_INDEX=${shard}")
  endforeach()
else()
  gtest_discover_tests(handvdb_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endif()

if(HANDVDB_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

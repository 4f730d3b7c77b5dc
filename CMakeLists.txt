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
# It instantiates OpenVDB's segmentation itself (clang cannot link Debian's GCC instantiation):
# no other file of a batch may include LevelSetUtil.h before it (see the file).
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/volume/LevelSetPieces.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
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
  # Under the sanitizers the suite runs as one process per test file (a GoogleTest filter of the
  # file's test suites) instead of one process per test: what a file builds once per process (a
  # rig, an anatomy, the skin rigs) is then built once, and ASan makes each build about ten times
  # slower (docs/errors.md, "Sanitizers"). A suite name belongs to one file only.
  foreach(src ${HANDVDB_TEST_SOURCES})
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${src})
    file(STRINGS ${src} testLines REGEX "^TEST(_F)?\\([A-Za-z0-9_]+,")
    set(suiteFilters "")
    foreach(line ${testLines})
      string(REGEX REPLACE "^TEST(_F)?\\(([A-Za-z0-9_]+),.*" "\\2.*" suiteFilter "${line}")
      list(APPEND suiteFilters ${suiteFilter})
    endforeach()
    list(REMOVE_DUPLICATES suiteFilters)
    if(suiteFilters)
      string(REPLACE ";" ":" filter "${suiteFilters}")
      get_filename_component(testFile ${src} NAME_WE)
      add_test(NAME ${testFile} COMMAND handvdb_tests --gtest_filter=${filter})
      set_tests_properties(${testFile} PROPERTIES TIMEOUT 2400)
    endif()
  endforeach()
  # Start the longest files first so that the two at a time finish together (seconds measured
  # under ASan on 2 cores, docs/performance.md "Build time and CI"; ctest keeps its own
  # measurements after the first run).
  set_tests_properties(test_anatomy PROPERTIES COST 174)
  set_tests_properties(test_animation PROPERTIES COST 136)
  set_tests_properties(test_skin PROPERTIES COST 106)
else()
  gtest_discover_tests(handvdb_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endif()

if(HANDVDB_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

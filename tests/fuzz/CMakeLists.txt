# libFuzzer targets for the readers (docs/errors.md). Clang only: configure the sanitizer build
# with -DCMAKE_CXX_COMPILER=clang++ -DHANDVDB_SANITIZE=ON -DHANDVDB_FUZZ=ON (what `make test` does).
# The reader sources are compiled a second time with coverage (-fsanitize=fuzzer-no-link) so that
# libFuzzer is guided by them; everything else comes from handvdb_lib (ASan + UBSan, no coverage).
# Their objects are linked before the library, so the archive's copies of them are never pulled.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HANDVDB_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()
set(HANDVDB_FUZZ_READER_SOURCES
  ${CMAKE_SOURCE_DIR}/src/io/SkeletonObj.cpp
  ${CMAKE_SOURCE_DIR}/src/io/JsonUtil.cpp
  ${CMAKE_SOURCE_DIR}/src/io/RigFile.cpp
  ${CMAKE_SOURCE_DIR}/src/io/AnatomyFile.cpp
  ${CMAKE_SOURCE_DIR}/src/io/MyoHandTendons.cpp
  ${CMAKE_SOURCE_DIR}/src/skeleton/Pose.cpp
  ${CMAKE_SOURCE_DIR}/src/animation/Animation.cpp
  ${CMAKE_SOURCE_DIR}/src/core/TriangleMesh.cpp
  ${CMAKE_SOURCE_DIR}/src/field/Hrbf.cpp)
# In the library these files stay out of the unity batches: a batch object that also held one of
# them would be pulled from the archive for its other files and define the reader twice.
set_source_files_properties(${HANDVDB_FUZZ_READER_SOURCES} DIRECTORY ${CMAKE_SOURCE_DIR}
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
add_library(handvdb_fuzz_readers OBJECT ${HANDVDB_FUZZ_READER_SOURCES})
target_compile_options(handvdb_fuzz_readers PRIVATE -fsanitize=fuzzer-no-link)
target_link_libraries(handvdb_fuzz_readers PRIVATE handvdb_lib)

set(HANDVDB_FUZZ_TARGETS obj stl rig pose anatomy animation)
foreach(name ${HANDVDB_FUZZ_TARGETS})
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp
                              $<TARGET_OBJECTS:handvdb_fuzz_readers>)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE handvdb_lib)
endforeach()


# The C++ core: one static library an area (semtwin_<area>; core's, header-only, is
# semtwin_core_base), each linking only the areas it builds on (docs/architecture.md). An area's
# headers are reachable only through its library: each has an include root of its own
# (build/native/layers/<area>, holding a link to that one folder), passed on to the areas that
# link it, so an include of an area not linked (an upward include) does not compile.
# semtwin_core gathers every area for the bindings, the tests and the benchmarks.
# A static library needs its dependencies only at the final link: without this, make would hold
# an area's compiles until every library below it were archived, and leave a core idle at each.
set(CMAKE_OPTIMIZE_DEPENDENCIES ON)
add_library(semtwin_core INTERFACE)
find_package(Threads REQUIRED)
set(SEMTWIN_LAYERS_DIR ${CMAKE_CURRENT_BINARY_DIR}/layers)

# semtwin_add_area(<area> [SOURCES <unit>...] [USES <area>...] [LIBS <external>...]), from the
# area's own folder.
function(semtwin_add_area area)
  cmake_parse_arguments(ARG "" "" "SOURCES;USES;LIBS" ${ARGN})
  set(target semtwin_${area})
  if(area STREQUAL "core")
    set(target semtwin_core_base)
  endif()
  set(root ${SEMTWIN_LAYERS_DIR}/${area})
  file(MAKE_DIRECTORY ${root})
  if(NOT EXISTS ${root}/${area})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${root}/${area} SYMBOLIC)
  endif()
  if(ARG_SOURCES)
    add_library(${target} STATIC ${ARG_SOURCES})
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
    set(scope PUBLIC)
  else()
    add_library(${target} INTERFACE)
    set(scope INTERFACE)
  endif()
  target_include_directories(${target} ${scope} ${root})
  foreach(used ${ARG_USES})
    if(used STREQUAL "core")
      target_link_libraries(${target} ${scope} semtwin_core_base)
    else()
      target_link_libraries(${target} ${scope} semtwin_${used})
    endif()
  endforeach()
  target_link_libraries(${target} ${scope} ${ARG_LIBS})
  target_link_libraries(semtwin_core INTERFACE ${target})
endfunction()

# Tests and benchmarks find the project's files through SEMTWIN_SOURCE_DIR and the test data
# (tests/data: images and ground truth, all in the repository) through SEMTWIN_TEST_DATA_DIR.
set(SEMTWIN_DATA_DEFINITIONS SEMTWIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             SEMTWIN_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")

# The longest test binaries' run times in seconds (serial, on the 2 cores): `ctest -j` starts the
# costliest first, which a fresh build has no record of. The others count as quick.
set(SEMTWIN_TEST_SECONDS live_test=40 surf_oxford_test=12 control_test=10 mapping_test=8 render_test=6)

# semtwin_add_test(<name> <source>...): a GoogleTest binary registered with CTest.
function(semtwin_add_test name)
  if(NOT SEMTWIN_BUILD_TESTS)
    return()
  endif()
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE semtwin_core GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ${SEMTWIN_DATA_DEFINITIONS})
  # GoogleTest and Eigen parsed once for every test binary (their flags are the same): about a
  # third of a fresh build's compile time went into parsing them again for each test file. The
  # first test binary builds the header; an object library would build it with -fPIC, which the
  # executables' -fPIE cannot use.
  get_property(pch_owner GLOBAL PROPERTY SEMTWIN_TEST_PCH_OWNER)
  if(pch_owner)
    target_precompile_headers(${name} REUSE_FROM ${pch_owner})
  else()
    target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <Eigen/Core> <Eigen/Dense> <string> <vector>)
    set_property(GLOBAL PROPERTY SEMTWIN_TEST_PCH_OWNER ${name})
  endif()
  add_test(NAME ${name} COMMAND ${name})
  foreach(entry ${SEMTWIN_TEST_SECONDS})
    if(entry MATCHES "^${name}=([0-9]+)$")
      set_tests_properties(${name} PROPERTIES COST ${CMAKE_MATCH_1})
    endif()
  endforeach()
endfunction()

# semtwin_add_benchmark(<name> <source>...): a Google Benchmark binary (not run by the tests).
function(semtwin_add_benchmark name)
  if(NOT SEMTWIN_BUILD_BENCHMARKS)
    return()
  endif()
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE semtwin_core benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE ${SEMTWIN_DATA_DEFINITIONS})
endfunction()

foreach(area core image features geometry setup kinematics collision sensor mapping render live calibration control)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${area}/CMakeLists.txt)
    add_subdirectory(src/${area})
  endif()
endforeach()
if(NOT SEMTWIN_SANITIZE)
  add_subdirectory(python)
endif()

# The libFuzzer targets (native/fuzz) need clang: when it is there, the build makes them in a
# project of their own (build/fuzz) and CTest replays each corpus and fuzzes a few seconds.
find_program(SEMTWIN_CLANGXX NAMES clang++ clang++-14)
set(SEMTWIN_FUZZ_SECONDS 3 CACHE STRING "Seconds each fuzz target fuzzes in CTest after its corpus")
if(SEMTWIN_BUILD_TESTS AND SEMTWIN_CLANGXX AND NOT SEMTWIN_SANITIZE)
  include(ExternalProject)
  ExternalProject_Add(semtwin_fuzzers
    SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fuzz
    BINARY_DIR ${CMAKE_BINARY_DIR}/fuzz
    CMAKE_ARGS -DCMAKE_CXX_COMPILER=${SEMTWIN_CLANGXX} -DCMAKE_BUILD_TYPE=RelWithDebInfo
    BUILD_ALWAYS ON
    INSTALL_COMMAND "")
  foreach(corpus setup_json image mesh protocol)
    add_test(NAME fuzz_${corpus}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz_test ${CMAKE_BINARY_DIR}/fuzz/fuzz_${corpus}
                     ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${corpus} ${SEMTWIN_FUZZ_SECONDS}
                     ${CMAKE_BINARY_DIR}/fuzz_findings)
    set_tests_properties(fuzz_${corpus} PROPERTIES COST 7)
  endforeach()
elseif(SEMTWIN_BUILD_TESTS AND NOT SEMTWIN_SANITIZE)
  message(STATUS "semtwin: no clang++, the fuzz targets are not built (apt-get install clang libclang-rt-14-dev)")
endif()

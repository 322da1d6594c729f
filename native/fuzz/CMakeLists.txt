# libFuzzer targets for every parser that reads outside data (docs/reliability.md). A project of its
# own, configured with clang (libFuzzer is clang's) by the main build's ExternalProject, or by
# scripts/fuzz. Each target compiles only the core units it exercises, under ASan and UBSan.
cmake_minimum_required(VERSION 3.18)
project(semtwin_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core)
find_package(OpenImageIO REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

set(SRC ${CMAKE_CURRENT_SOURCE_DIR}/../src)
set(SANITIZERS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)

# semtwin_fuzz_target(<name> <fuzz source> <core units>...)
function(semtwin_fuzz_target name main)
  add_executable(${name} ${main})
  foreach(unit ${ARGN})
    target_sources(${name} PRIVATE ${SRC}/${unit})
  endforeach()
  target_include_directories(${name} PRIVATE ${SRC})
  target_compile_options(${name} PRIVATE -O1 -g -fno-omit-frame-pointer ${SANITIZERS})
  target_link_options(${name} PRIVATE ${SANITIZERS})
  target_link_libraries(${name} PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS}
                                        OpenImageIO::OpenImageIO)
  target_compile_definitions(${name} PRIVATE SEMTWIN_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
endfunction()

semtwin_fuzz_target(fuzz_setup_json fuzz_setup_json.cpp setup/json_reader.cpp setup/setup.cpp image/tone_response.cpp)
semtwin_fuzz_target(fuzz_image fuzz_image.cpp image/gray_image.cpp)
semtwin_fuzz_target(fuzz_mesh fuzz_mesh.cpp collision/mesh_loader.cpp)
semtwin_fuzz_target(fuzz_protocol fuzz_protocol.cpp control/line_channel.cpp control/protocol_replies.cpp)

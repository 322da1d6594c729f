cmake_minimum_required(VERSION 3.18)
project(semtwin VERSION 0.1.0 LANGUAGES CXX)

# The Python extension must match the interpreter Blender shares (Debian's /usr/bin/python3).
set(SEMTWIN_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python interpreter the extension is built for")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(SEMTWIN_BUILD_TESTS "Build the GoogleTest unit tests" ON)
option(SEMTWIN_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
# ASan + UBSan over the core and its tests (scripts/check_sanitizers). The Python extension is not
# built then: an instrumented module cannot be loaded by an uninstrumented interpreter, and it must
# not replace the add-on's own module in the source tree.
option(SEMTWIN_SANITIZE "Build the core and its tests with AddressSanitizer and UBSan" OFF)
if(SEMTWIN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

set(Python_EXECUTABLE ${SEMTWIN_PYTHON})
find_package(Python 3.11 EXACT REQUIRED COMPONENTS Interpreter Development.Module)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc features2d calib3d imgcodecs videoio aruco)
find_package(OpenImageIO REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(pybind11 2.10 REQUIRED)

if(SEMTWIN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(SEMTWIN_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(native)

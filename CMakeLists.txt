cmake_minimum_required(VERSION 3.25)
project(clshade VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CLSHADE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CLSHADE_BUILD_BENCH "Build the benchmarks" ON)
option(CLSHADE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CLSHADE_FUZZ "Build the libFuzzer targets in fuzz/ (needs CMAKE_CXX_COMPILER=clang++)" OFF)
option(CLSHADE_GLREF "Build the OSMesa OpenGL reference renderer that the agreement tests use (libosmesa6-dev)" ON)

find_package(Threads REQUIRED)
find_package(OpenCL REQUIRED)
find_package(glm REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian 12's OpenImageIO config lists /usr/include/opencv4 among its include folders even
# when OpenCV is not installed, which CMake rejects; keep only the folders that exist.
get_target_property(_oiio_includes OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
list(FILTER _oiio_includes EXCLUDE REGEX "opencv4")
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_includes}")
find_package(OpenEXR REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(libdeflate REQUIRED IMPORTED_TARGET libdeflate)
pkg_check_modules(libisal REQUIRED IMPORTED_TARGET libisal)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)

# Every target compiles its files eight to a translation unit (a unity build, CMake's
# default batch; -DCMAKE_UNITY_BUILD_BATCH_SIZE sets another): the headers
# and templates they share (JSON, OpenCL's C++ bindings, GoogleTest, OpenMesh) are parsed,
# instantiated and optimised once per eight files. In a fresh release build on 2 cores the
# compiler's time went from 822 s to 577 s (docs/ci-timings.md). The files of a target
# share one namespace: a file's local names are unique in its target. Files with hot loops
# are left out (host/CMakeLists.txt). -DCMAKE_UNITY_BUILD=OFF compiles file by file.
if(NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
endif()

add_library(clshade_warnings INTERFACE)
target_compile_options(clshade_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(CLSHADE_SANITIZE)
  target_compile_options(clshade_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                    -fno-sanitize-recover=undefined)
  target_link_options(clshade_warnings INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(kernels)
add_subdirectory(host)
add_subdirectory(tools)
if(CLSHADE_FUZZ)
  add_subdirectory(fuzz)
endif()
if(CLSHADE_GLREF)
  add_subdirectory(bench/glref)
endif()
if(CLSHADE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CLSHADE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

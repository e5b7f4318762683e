# clshade-glref: an independent OpenGL (Mesa llvmpipe via OSMesa) renderer of the classic
# GLSL lighting model, used to check clshade's images and to time llvmpipe.
#
# Built by the top-level project through add_subdirectory(bench/glref), or on its own:
#   cmake -G Ninja -S bench/glref -B /tmp/glref-build && cmake --build /tmp/glref-build
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(clshade_glref LANGUAGES CXX)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

find_package(PkgConfig REQUIRED)
# libosmesa6-dev. libOSMesa exports the whole GL API itself: libGL is not linked.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(OpenMesh REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian 12's OpenImageIO config names /usr/include/opencv4 as an include directory although
# libopenimageio-dev does not bring it (CMake then refuses to generate). Drop include
# directories that do not exist rather than install OpenCV for nothing.
foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(_dirs OpenImageIO::OpenImageIO ${_prop})
  if(_dirs)
    set(_kept "")
    foreach(_dir IN LISTS _dirs)
      if(EXISTS "${_dir}" OR _dir MATCHES "^\\$<")
        list(APPEND _kept "${_dir}")
      endif()
    endforeach()
    if(NOT _kept STREQUAL _dirs)
      set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${_prop} "${_kept}")
    endif()
  endif()
endforeach()
find_package(glm REQUIRED)
find_package(CLI11 REQUIRED)

add_executable(clshade-glref glref.cpp mtl_reader.cpp tangent_frame.cpp)
target_compile_features(clshade-glref PRIVATE cxx_std_17)
target_compile_options(clshade-glref PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra>)
target_link_libraries(clshade-glref PRIVATE
  PkgConfig::OSMESA
  OpenMeshCore
  nlohmann_json::nlohmann_json
  OpenImageIO::OpenImageIO
  glm::glm
  CLI11::CLI11)

# The image agreement tool; only when built inside clshade (it uses clshade_testing).
if(TARGET clshade_testing)
  add_executable(clshade-imgdiff imgdiff.cpp)
  target_link_libraries(clshade-imgdiff PRIVATE clshade_testing CLI11::CLI11 clshade_warnings)
endif()

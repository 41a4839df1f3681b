cmake_minimum_required(VERSION 3.25)
project(startle VERSION 0.1.0 LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(STARTLE_WERROR "Treat warnings as errors (CI)" OFF)
option(STARTLE_PCH "Precompile the heavy third-party headers (faster builds)" ON)
set(STARTLE_SANITIZE "" CACHE STRING "Comma-separated sanitizers, e.g. address,undefined")

# One place for the flags every target of ours gets.
add_library(startle_flags INTERFACE)
target_compile_options(startle_flags INTERFACE -Wall -Wextra -Wpedantic)
if(STARTLE_WERROR)
  # GCC 12's flow-based warnings (maybe-uninitialized, array-bounds, stringop-*) change with
  # the optimisation level and fire falsely inside sanitizer-instrumented Eigen/OpenCV/Beast
  # templates; they stay visible as warnings but do not fail the build.
  target_compile_options(startle_flags INTERFACE -Werror -Wno-error=maybe-uninitialized
    -Wno-error=array-bounds -Wno-error=stringop-overflow -Wno-error=stringop-overread
    -Wno-error=null-dereference -Wno-error=free-nonheap-object)
endif()
if(STARTLE_SANITIZE)
  target_compile_options(startle_flags INTERFACE -fsanitize=${STARTLE_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(startle_flags INTERFACE -fsanitize=${STARTLE_SANITIZE})
endif()
target_include_directories(startle_flags INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(startle_flags INTERFACE
  STARTLE_VERSION="${PROJECT_VERSION}"
  STARTLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Heavy third-party headers every target parses; precompiled once per target.
set(STARTLE_PCH_COMMON <string> <vector> <map> <memory> <functional> <filesystem> <algorithm>
    <cmath> <stdexcept> <nlohmann/json.hpp> <Eigen/Core> <spdlog/spdlog.h> <opencv2/core.hpp>)
function(startle_precompile target)
  if(STARTLE_PCH)
    target_precompile_headers(${target} PRIVATE ${STARTLE_PCH_COMMON} ${ARGN})
  endif()
endfunction()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn videoio)
find_package(Boost 1.81 EXACT REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(SAMPLERATE REQUIRED IMPORTED_TARGET samplerate)

add_subdirectory(core)
add_subdirectory(models)
add_subdirectory(server)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

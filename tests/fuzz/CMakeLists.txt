# libFuzzer targets (issue 20). A separate, small project so it can be built with clang without
# touching the main build: it compiles only the product sources the targets reach (HTTP, REST,
# WebSocket, store, config, study, the audio reader, the scenario loader) — no OpenCV, no models.
#
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz -j2
#
# or `make fuzz`, which also runs them (see tests/fuzz/README.md).
cmake_minimum_required(VERSION 3.25)
project(startle_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# -O1 as sanitizers recommend; line tables (-g1) give findings symbolised stacks with file:line
# at a much lower compile cost than -g, as in the main CI build.
set(CMAKE_BUILD_TYPE Fuzz CACHE STRING "" FORCE)
set(CMAKE_CXX_FLAGS_FUZZ "-O1 -g1" CACHE STRING "compiler flags of the Fuzz build type")

get_filename_component(STARTLE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
file(READ ${STARTLE_ROOT}/CMakeLists.txt startle_top)
string(REGEX MATCH "project\\(startle VERSION ([0-9.]+)" _ ${startle_top})
set(STARTLE_VERSION ${CMAKE_MATCH_1})

find_package(Threads REQUIRED)
find_package(Boost 1.81 EXACT REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)  # headers only (server_app.cpp → motion/video route headers)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SAMPLERATE REQUIRED IMPORTED_TARGET samplerate)
pkg_check_modules(OPENCV_HEADERS REQUIRED opencv4)  # headers only (cv::Rect2d in the scenario type)

set(FUZZ_SANITIZERS address,undefined)
add_library(fuzz_flags INTERFACE)
# Every object is instrumented for coverage (fuzzer-no-link); only the targets link libFuzzer.
# UBSan's vptr check is off: its type cache has 128 entries, and every miss costs four system
# calls (a pipe to probe the memory), which in the asio/Beast server made each exchange several
# times slower; all other UBSan checks and ASan stay on and fatal.
target_compile_options(fuzz_flags INTERFACE -fsanitize=fuzzer-no-link,${FUZZ_SANITIZERS} -fno-sanitize=vptr
  -fno-sanitize-recover=all -fno-omit-frame-pointer -Wall -Wextra -Wno-unused-parameter)
target_link_options(fuzz_flags INTERFACE -fsanitize=${FUZZ_SANITIZERS})
target_include_directories(fuzz_flags INTERFACE ${STARTLE_ROOT})
target_include_directories(fuzz_flags SYSTEM INTERFACE ${OPENCV_HEADERS_INCLUDE_DIRS})
target_compile_definitions(fuzz_flags INTERFACE
  BOOST_BEAST_USE_STD_STRING_VIEW  # as the main build (server/CMakeLists.txt)
  STARTLE_VERSION="${STARTLE_VERSION}"
  STARTLE_SOURCE_DIR="${STARTLE_ROOT}")
target_link_libraries(fuzz_flags INTERFACE Boost::headers nlohmann_json::nlohmann_json spdlog::spdlog
  Eigen3::Eigen SQLite::SQLite3 PkgConfig::SNDFILE PkgConfig::SAMPLERATE Threads::Threads)

# The product sources under test, whole folders globbed so that a new unit in one of them is
# picked up without an edit here. A static library: each target links only the objects it uses.
set(dirs server/http server/api server/ws server/study core/config core/store core/study core/util)
set(product_sources
  ${STARTLE_ROOT}/server/app/server_app.cpp      # the real wiring of routes, hub and listener
  ${STARTLE_ROOT}/core/pipeline/event_bus.cpp
  ${STARTLE_ROOT}/core/pipeline/scenario.cpp     # the scenario loader (FuzzController, scenario_file)
  ${STARTLE_ROOT}/core/audio/audio_io.cpp        # the upload decoder (FuzzController, audio_reader)
  ${STARTLE_ROOT}/core/fusion/relation_table.cpp # ServerApp checks scenario verdicts against
  ${STARTLE_ROOT}/server/events/event_json.cpp   # events become JSON for the stream and the store
  ${STARTLE_ROOT}/core/pipeline/trial_record.cpp # ... with the motion, detection and pair JSON
  ${STARTLE_ROOT}/core/pipeline/stage_timings.cpp
  ${STARTLE_ROOT}/core/fusion/source_scorer.cpp
  ${STARTLE_ROOT}/models/detector/detector_spec.cpp)  # the objects the relation table and detector know
foreach(d ${dirs})
  file(GLOB d_sources CONFIGURE_DEPENDS ${STARTLE_ROOT}/${d}/*.cpp)
  list(APPEND product_sources ${d_sources})
endforeach()
add_library(startle_fuzz_product STATIC ${product_sources})
target_link_libraries(startle_fuzz_product PUBLIC fuzz_flags)
set(pch <string> <vector> <map> <memory> <functional> <filesystem> <nlohmann/json.hpp> <spdlog/spdlog.h>)
set(pch_net <boost/asio.hpp> <boost/beast/core.hpp> <boost/beast/http.hpp> <boost/beast/websocket.hpp>)
target_precompile_headers(startle_fuzz_product PRIVATE ${pch} ${pch_net})

# The harness support: helpers (fuzz_util) and the in-process server (fuzz_server), separate
# objects so that the targets without a server do not link one.
add_library(startle_fuzz_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_util.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_server.cpp)
target_link_libraries(startle_fuzz_support PUBLIC startle_fuzz_product)
target_precompile_headers(startle_fuzz_support REUSE_FROM startle_fuzz_product)

set(FUZZ_TARGETS http_request json_body ws_message audio_reader scenario_file study_definition)
foreach(name ${FUZZ_TARGETS})
  add_executable(${name}_fuzzer ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzzer.cpp)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name}_fuzzer PRIVATE startle_fuzz_support startle_fuzz_product)
  target_precompile_headers(${name}_fuzzer REUSE_FROM startle_fuzz_product)
endforeach()

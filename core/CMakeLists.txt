# startle_core: everything under core/ that is not learned. Sources are globbed so a new
# unit is a new file, not a CMake edit.
file(GLOB_RECURSE STARTLE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(startle_core STATIC ${STARTLE_CORE_SOURCES})
target_link_libraries(startle_core
  PUBLIC startle_flags Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog
         ${OpenCV_LIBS} SQLite::SQLite3 PkgConfig::SNDFILE PkgConfig::FFTW3F
         PkgConfig::SAMPLERATE Threads::Threads)
target_include_directories(startle_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
startle_precompile(startle_core)

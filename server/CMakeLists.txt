# The startle executable. Commands register themselves (server/cli/command_registry.hpp),
# so every .cpp here is linked directly into the executable, never through a static library
# (which would drop the unreferenced registration objects).
file(GLOB_RECURSE STARTLE_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(startle ${STARTLE_SERVER_SOURCES})
target_link_libraries(startle PRIVATE startle_models startle_core CLI11::CLI11 Boost::headers)
startle_precompile(startle <boost/asio.hpp> <boost/beast/core.hpp> <boost/beast/http.hpp> <CLI/CLI.hpp>)

# The network code (server/http: the HTTP/WebSocket listener, routing, limits; server/robot_link:
# the NAOqi bridge's transport on it): a static library, so the composition root can link it.
file(GLOB STARTLE_NET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/http/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/robot_link/*.cpp)
add_library(startle_net STATIC ${STARTLE_NET_SOURCES})
target_link_libraries(startle_net PUBLIC startle_core Boost::headers)
target_compile_definitions(startle_net PUBLIC BOOST_BEAST_USE_STD_STRING_VIEW)
startle_precompile(startle_net <boost/asio.hpp> <boost/beast/core.hpp> <boost/beast/http.hpp> <boost/beast/websocket.hpp>)

# The composition root (server/product/): the real models behind core's ports and the builder
# every command shares; and server/events/, where trial events become JSON. A static library so tests of any area can build the product pipeline.
file(GLOB STARTLE_PRODUCT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/product/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/events/*.cpp)
add_library(startle_product STATIC ${STARTLE_PRODUCT_SOURCES})
target_link_libraries(startle_product PUBLIC startle_net startle_models startle_core)
startle_precompile(startle_product)

# The startle executable. Commands register themselves (server/cli/command_registry.hpp), so
# main.cpp, cli/ and commands/ are linked directly into the executable. Everything else under
# server/ (HTTP, WebSocket, REST, streams) is an OBJECT library: its objects are all linked into
# the executable (nothing dropped) and the server tests link the same objects in-process.
file(GLOB_RECURSE STARTLE_SERVER_ALL CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
set(STARTLE_SERVER_EXE_SOURCES "")
set(STARTLE_SERVER_LIB_SOURCES "")
foreach(src ${STARTLE_SERVER_ALL})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
  if(rel MATCHES "^(product|events|http|robot_link)/")
    continue()
  elseif(rel STREQUAL "main.cpp" OR rel MATCHES "^(commands|cli)/")
    list(APPEND STARTLE_SERVER_EXE_SOURCES ${src})
  else()
    list(APPEND STARTLE_SERVER_LIB_SOURCES ${src})
  endif()
endforeach()
add_library(startle_server OBJECT ${STARTLE_SERVER_LIB_SOURCES})
target_link_libraries(startle_server PUBLIC startle_product startle_models startle_core Boost::headers)
target_compile_definitions(startle_server PUBLIC BOOST_BEAST_USE_STD_STRING_VIEW)
add_executable(startle ${STARTLE_SERVER_EXE_SOURCES})
target_link_libraries(startle PRIVATE startle_server startle_product startle_models startle_core CLI11::CLI11 Boost::headers)
target_compile_definitions(startle PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
startle_precompile(startle_server <boost/asio.hpp> <boost/beast/core.hpp> <boost/beast/http.hpp> <boost/beast/websocket.hpp>)
startle_precompile(startle <CLI/CLI.hpp>)

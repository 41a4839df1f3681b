# One GoogleTest executable per folder tests/<area>/ (named startle_test_<area>); every test is
# registered with CTest. Tests find the real binary through STARTLE_BINARY and the shared
# fixtures through STARTLE_DATA / STARTLE_TEST_MODELS (see tests/support/test_env.hpp).
find_package(GTest REQUIRED)
include(GoogleTest)

# Blocking HTTP/WebSocket clients for tests over real sockets (tests/support/http_client.hpp):
# their Beast/Asio code is compiled here once instead of in every test file that uses them.
add_library(startle_test_support STATIC support/http_client.cpp)
target_link_libraries(startle_test_support PUBLIC startle_flags nlohmann_json::nlohmann_json Boost::headers
  Threads::Threads)
target_compile_definitions(startle_test_support PUBLIC BOOST_BEAST_USE_STD_STRING_VIEW)

file(GLOB STARTLE_TEST_AREAS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(area_dir ${STARTLE_TEST_AREAS})
  if(NOT IS_DIRECTORY ${area_dir})
    continue()
  endif()
  get_filename_component(area ${area_dir} NAME)
  file(GLOB_RECURSE area_sources CONFIGURE_DEPENDS ${area_dir}/*_test.cpp)
  if(NOT area_sources)
    continue()
  endif()
  set(target startle_test_${area})
  add_executable(${target} ${area_sources})
  target_link_libraries(${target} PRIVATE startle_product startle_models startle_core GTest::gtest GTest::gtest_main)
  if(area STREQUAL "server")
    # In-process server tests use the same HTTP/WebSocket/REST objects as the executable.
    target_link_libraries(${target} PRIVATE startle_server startle_test_support)
  endif()
  target_compile_definitions(${target} PRIVATE
    STARTLE_BINARY="$<TARGET_FILE:startle>"
    STARTLE_DEFAULT_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
    STARTLE_DEFAULT_TEST_MODELS="${PROJECT_SOURCE_DIR}/../shared/models")
  add_dependencies(${target} startle)
  # One precompiled header for every test area (the same headers and flags): compiling it once
  # instead of once per area saves minutes of an instrumented CI build.
  if(STARTLE_PCH AND STARTLE_TEST_PCH_OWNER)
    target_precompile_headers(${target} REUSE_FROM ${STARTLE_TEST_PCH_OWNER})
  else()
    startle_precompile(${target} <gtest/gtest.h>)
    set(STARTLE_TEST_PCH_OWNER ${target})
  endif()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${area})
endforeach()

# Browser tests (tests/web/*.test.mjs) run the real server in headless Chromium.
file(GLOB STARTLE_BROWSER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*.test.mjs)
foreach(browser_test ${STARTLE_BROWSER_TESTS})
  get_filename_component(name ${browser_test} NAME_WE)
  add_test(NAME web.${name} COMMAND node ${browser_test})
  set_tests_properties(web.${name} PROPERTIES LABELS web
    ENVIRONMENT "STARTLE_BINARY=$<TARGET_FILE:startle>;STARTLE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()

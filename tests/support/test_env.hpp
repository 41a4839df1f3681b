// Where tests find things: the real startle binary, the shared fixtures (STARTLE_DATA,
// STARTLE_TEST_MODELS) and a scratch directory. Tests that need absent fixtures skip loudly.
#pragma once
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace startle::test {

inline std::filesystem::path binary() { return STARTLE_BINARY; }
inline std::filesystem::path source_dir() { return STARTLE_SOURCE_DIR; }

inline std::filesystem::path data_dir() {
  const char* env = std::getenv("STARTLE_DATA");
  return env && *env ? std::filesystem::path(env) : std::filesystem::path(STARTLE_DEFAULT_DATA);
}

inline std::filesystem::path test_models_dir() {
  const char* env = std::getenv("STARTLE_TEST_MODELS");
  return env && *env ? std::filesystem::path(env) : std::filesystem::path(STARTLE_DEFAULT_TEST_MODELS);
}

// A fresh, empty directory for this test (removed and recreated on each call).
inline std::filesystem::path scratch_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("startle-test-" + std::to_string(::getpid())) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace startle::test

// Skips the current test with a clear message when a fixture path is missing.
#define STARTLE_REQUIRE_PATH(p)                                                               \
  do {                                                                                        \
    if (!std::filesystem::exists(p))                                                          \
      GTEST_SKIP() << "fixture not found: " << (p) << " (set STARTLE_DATA / STARTLE_TEST_MODELS)"; \
  } while (0)

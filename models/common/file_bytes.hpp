// A whole binary file in memory (model files that are parsed or merged before OpenCV reads them).
#pragma once
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace startle::models {

// Throws std::runtime_error naming the file when it cannot be read.
inline std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return s.str();
}

}  // namespace startle::models

// Serves the built dashboard (web/dist) read-only: MIME types, ETag / If-None-Match, byte
// ranges, no path traversal, index.html for directories.
#pragma once
#include <filesystem>

#include "server/http/router.hpp"

namespace startle::server {

std::string mime_type_for(const std::filesystem::path& file);

class StaticFiles {
 public:
  explicit StaticFiles(std::filesystem::path root);
  Response serve(const Request& req) const;

 private:
  std::filesystem::path root_;
};

}  // namespace startle::server

// The operator token that guards control and mutating endpoints: from $STARTLE_TOKEN, else the
// config, else <data_dir>/operator_token (generated with a CSPRNG at first start, mode 0600,
// and printed once). Comparison is constant-time.
#pragma once
#include <filesystem>
#include <iosfwd>
#include <string>

#include "server/http/router.hpp"

namespace startle::server {

class OperatorAuth {
 public:
  // `announce` receives the one-time message when a token is generated (nullptr: log only).
  OperatorAuth(const std::string& configured, const std::filesystem::path& data_dir, bool public_read,
               std::ostream* announce);

  bool token_ok(const std::string& token) const;
  bool request_ok(const Request& req) const;
  void require(const Request& req) const;       // throws HttpError 401
  void require_read(const Request& req) const;  // 401 only when reads are not public
  const std::string& token() const { return token_; }
  std::string source() const { return source_; }
  bool public_read() const { return public_read_; }

 private:
  std::string token_;
  std::string source_;  // env | config | file | generated
  bool public_read_;
};

}  // namespace startle::server

#include "server/api/operator_auth.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <ostream>
#include <random>

#include "server/http/http_util.hpp"

namespace startle::server {
namespace fs = std::filesystem;

namespace {

std::string generate_token() {
  // std::random_device reads the kernel CSPRNG on Linux (getrandom / /dev/urandom).
  std::random_device rd;
  static const char* hex = "0123456789abcdef";
  std::string t;
  for (int i = 0; i < 16; ++i) {
    const unsigned v = rd();
    for (int k = 0; k < 4; ++k) {
      t.push_back(hex[(v >> (8 * k + 4)) & 0xf]);
      t.push_back(hex[(v >> (8 * k)) & 0xf]);
    }
  }
  return t.substr(0, 48);
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

OperatorAuth::OperatorAuth(const std::string& configured, const fs::path& data_dir, bool public_read,
                           std::ostream* announce)
    : public_read_(public_read) {
  const char* env = std::getenv("STARTLE_TOKEN");
  if (env && *env) {
    token_ = env;
    source_ = "env";
  } else if (!configured.empty()) {
    token_ = configured;
    source_ = "config";
  } else {
    const fs::path file = data_dir / "operator_token";
    std::ifstream in(file);
    if (in) {
      std::string t;
      std::getline(in, t);
      token_ = trim(t);
      source_ = "file";
    }
    if (token_.empty()) {
      token_ = generate_token();
      fs::create_directories(data_dir);
      const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
      if (fd < 0) throw std::runtime_error("cannot write the operator token to " + file.string());
      const std::string line = token_ + "\n";
      const bool ok = ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size());
      ::close(fd);
      if (!ok) throw std::runtime_error("cannot write the operator token to " + file.string());
      source_ = "generated";
      spdlog::info("generated a new operator token in {}", file.string());
      if (announce)
        *announce << "startle: operator token (shown once; kept in " << file.string() << "): " << token_ << std::endl;
    }
  }
  if (token_.size() < 8) throw std::runtime_error("the operator token must be at least 8 characters");
}

bool OperatorAuth::token_ok(const std::string& token) const {
  if (token.size() != token_.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < token.size(); ++i) diff |= static_cast<unsigned char>(token[i] ^ token_[i]);
  return diff == 0;
}

bool OperatorAuth::request_ok(const Request& req) const { return token_ok(request_token(req)); }

void OperatorAuth::require(const Request& req) const {
  const auto t = request_token(req);
  if (t.empty())
    throw HttpError(http::status::unauthorized, "operator token required",
                    "send 'Authorization: Bearer <token>'");
  if (!token_ok(t)) throw HttpError(http::status::unauthorized, "invalid operator token");
}

void OperatorAuth::require_read(const Request& req) const {
  if (!public_read_) require(req);
}

}  // namespace startle::server

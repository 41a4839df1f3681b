#include "models/common/tensor_archive.hpp"

#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>

namespace startle::models {
namespace {

constexpr char kMagic[4] = {'S', 'T', 'L', 'T'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint64_t kMaxNameBytes = 1024;
constexpr std::uint32_t kMaxDims = 8;

void put_u32(std::ostream& out, std::uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); }
void put_u64(std::ostream& out, std::uint64_t v) { out.write(reinterpret_cast<const char*>(&v), 8); }

// Reads from an in-memory copy of the file so every length can be checked against what is left.
class Reader {
 public:
  Reader(std::string bytes, std::string file) : bytes_(std::move(bytes)), file_(std::move(file)) {}
  void need(std::uint64_t n, const char* what) const {
    if (n > bytes_.size() - pos_) throw ModelFileError(file_, std::string("truncated while reading ") + what);
  }
  std::uint32_t u32(const char* what) { need(4, what); std::uint32_t v; std::memcpy(&v, bytes_.data() + pos_, 4); pos_ += 4; return v; }
  std::uint64_t u64(const char* what) { need(8, what); std::uint64_t v; std::memcpy(&v, bytes_.data() + pos_, 8); pos_ += 8; return v; }
  std::string str(std::uint64_t n, const char* what) { need(n, what); std::string s = bytes_.substr(pos_, n); pos_ += n; return s; }
  void floats(std::vector<float>& out, std::uint64_t n, const char* what) {
    if (n > (bytes_.size() - pos_) / 4) throw ModelFileError(file_, std::string("truncated while reading ") + what);
    out.resize(n);
    std::memcpy(out.data(), bytes_.data() + pos_, n * 4);
    pos_ += n * 4;
  }
  bool done() const { return pos_ == bytes_.size(); }
  const std::string& file() const { return file_; }

 private:
  std::string bytes_;
  std::string file_;
  std::size_t pos_ = 0;
};

std::string shape_text(const std::vector<std::int64_t>& s) {
  std::string t = "[";
  for (size_t i = 0; i < s.size(); ++i) t += (i ? ", " : "") + std::to_string(s[i]);
  return t + "]";
}

}  // namespace

const Tensor& TensorArchive::get(const std::string& name, const std::vector<std::int64_t>& expected_shape) const {
  auto it = tensors.find(name);
  if (it == tensors.end()) throw ModelFileError("model", "missing tensor '" + name + "'");
  if (it->second.shape != expected_shape)
    throw ModelFileError("model", "tensor '" + name + "' has shape " + shape_text(it->second.shape) + ", expected " +
                                      shape_text(expected_shape));
  return it->second;
}

void TensorArchive::put(const std::string& name, std::vector<std::int64_t> shape, std::vector<float> values) {
  const auto n = std::accumulate(shape.begin(), shape.end(), std::int64_t{1}, std::multiplies<>());
  if (n != static_cast<std::int64_t>(values.size()))
    throw std::invalid_argument("tensor '" + name + "': shape " + shape_text(shape) + " does not match " +
                                std::to_string(values.size()) + " values");
  tensors[name] = Tensor{std::move(shape), std::move(values)};
}

void save_tensor_archive(const TensorArchive& archive, const std::filesystem::path& file) {
  std::ostringstream out;
  out.write(kMagic, 4);
  put_u32(out, kVersion);
  const std::string meta = archive.metadata.dump();
  put_u64(out, meta.size());
  out.write(meta.data(), static_cast<std::streamsize>(meta.size()));
  put_u32(out, static_cast<std::uint32_t>(archive.tensors.size()));
  for (const auto& [name, t] : archive.tensors) {
    put_u64(out, name.size());
    out.write(name.data(), static_cast<std::streamsize>(name.size()));
    put_u32(out, static_cast<std::uint32_t>(t.shape.size()));
    for (auto d : t.shape) put_u64(out, static_cast<std::uint64_t>(d));
    out.write(reinterpret_cast<const char*>(t.values.data()), static_cast<std::streamsize>(t.values.size() * 4));
  }
  // Write to a temporary file and rename, so a crash never leaves half a model behind.
  const auto tmp = std::filesystem::path(file.string() + ".tmp");
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw ModelFileError(file.string(), "cannot open for writing");
    const std::string bytes = out.str();
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!f) throw ModelFileError(file.string(), "write failed");
  }
  std::filesystem::rename(tmp, file);
}

TensorArchive load_tensor_archive(const std::filesystem::path& file) {
  std::ifstream f(file, std::ios::binary);
  if (!f) throw ModelFileError(file.string(), "cannot open model file");
  std::ostringstream s;
  s << f.rdbuf();
  Reader r(s.str(), file.string());
  if (r.str(4, "magic") != std::string(kMagic, 4)) throw ModelFileError(file.string(), "not a startle model file (bad magic)");
  const auto version = r.u32("version");
  if (version != kVersion) throw ModelFileError(file.string(), "unsupported model file version " + std::to_string(version));
  TensorArchive a;
  const auto meta_len = r.u64("metadata length");
  try {
    a.metadata = nlohmann::json::parse(r.str(meta_len, "metadata"));
  } catch (const nlohmann::json::parse_error& e) {
    throw ModelFileError(file.string(), std::string("corrupt metadata: ") + e.what());
  }
  const auto count = r.u32("tensor count");
  for (std::uint32_t i = 0; i < count; ++i) {
    const auto name_len = r.u64("tensor name length");
    if (name_len == 0 || name_len > kMaxNameBytes) throw ModelFileError(file.string(), "corrupt tensor name length");
    std::string name = r.str(name_len, "tensor name");
    const auto ndim = r.u32("tensor rank");
    if (ndim > kMaxDims) throw ModelFileError(file.string(), "tensor '" + name + "' has absurd rank " + std::to_string(ndim));
    Tensor t;
    std::uint64_t n = 1;
    for (std::uint32_t d = 0; d < ndim; ++d) {
      const auto dim = r.u64("tensor shape");
      if (dim > (std::uint64_t{1} << 32) || (dim && n > (std::uint64_t{1} << 40) / dim))
        throw ModelFileError(file.string(), "tensor '" + name + "' has an absurd shape");
      n *= dim;
      t.shape.push_back(static_cast<std::int64_t>(dim));
    }
    r.floats(t.values, n, ("tensor '" + name + "'").c_str());
    a.tensors.emplace(std::move(name), std::move(t));
  }
  if (!r.done()) throw ModelFileError(file.string(), "trailing bytes after the last tensor");
  return a;
}

}  // namespace startle::models

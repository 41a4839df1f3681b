// The weight file format shared by startle's own networks: named float32 tensors plus a JSON
// metadata block (hyper-parameters, class names, normalisation). Reading checks the magic,
// version, every length against the file size and every shape, so a truncated or corrupt
// file is a clear error, never a crash or a huge allocation.
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace startle::models {

struct Tensor {
  std::vector<std::int64_t> shape;
  std::vector<float> values;  // row-major
  std::size_t size() const { return values.size(); }
};

class ModelFileError : public std::runtime_error {
 public:
  ModelFileError(const std::string& file, const std::string& reason)
      : std::runtime_error(file + ": " + reason) {}
};

struct TensorArchive {
  nlohmann::json metadata = nlohmann::json::object();
  std::map<std::string, Tensor> tensors;

  // Throws ModelFileError if the tensor is missing or its shape differs.
  const Tensor& get(const std::string& name, const std::vector<std::int64_t>& expected_shape) const;
  void put(const std::string& name, std::vector<std::int64_t> shape, std::vector<float> values);
};

void save_tensor_archive(const TensorArchive& archive, const std::filesystem::path& file);
TensorArchive load_tensor_archive(const std::filesystem::path& file);

}  // namespace startle::models

#include "models/common/tensor_archive.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "tests/support/test_env.hpp"

using namespace startle::models;
namespace fs = std::filesystem;

namespace {
std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void write_bytes(const fs::path& p, const std::string& b) { std::ofstream(p, std::ios::binary) << b; }
}  // namespace

TEST(TensorArchive, RoundTrip) {
  auto dir = startle::test::scratch_dir("archive-roundtrip");
  TensorArchive a;
  a.metadata = {{"classes", {"dog_bark", "siren"}}};
  a.put("w", {2, 3}, {1, 2, 3, 4, 5, 6});
  a.put("b", {3}, {0.5f, -1, 2});
  save_tensor_archive(a, dir / "m.bin");
  auto b = load_tensor_archive(dir / "m.bin");
  EXPECT_EQ(b.metadata, a.metadata);
  EXPECT_EQ(b.get("w", {2, 3}).values, a.tensors["w"].values);
  EXPECT_THROW(b.get("w", {3, 2}), ModelFileError);
  EXPECT_THROW(b.get("nope", {1}), ModelFileError);
  EXPECT_THROW(a.put("x", {2, 2}, {1, 2, 3}), std::invalid_argument);
}

TEST(TensorArchive, CorruptFilesGiveClearErrors) {
  auto dir = startle::test::scratch_dir("archive-corrupt");
  TensorArchive a;
  a.put("w", {4, 4}, std::vector<float>(16, 1.0f));
  save_tensor_archive(a, dir / "good.bin");
  const std::string good = read_bytes(dir / "good.bin");

  EXPECT_THROW(load_tensor_archive(dir / "missing.bin"), ModelFileError);
  write_bytes(dir / "empty.bin", "");
  EXPECT_THROW(load_tensor_archive(dir / "empty.bin"), ModelFileError);
  write_bytes(dir / "magic.bin", "XXXX" + good.substr(4));
  EXPECT_THROW(load_tensor_archive(dir / "magic.bin"), ModelFileError);
  // Every truncation point fails cleanly.
  for (size_t cut = 0; cut < good.size(); cut += 7) {
    write_bytes(dir / "cut.bin", good.substr(0, cut));
    EXPECT_THROW(load_tensor_archive(dir / "cut.bin"), ModelFileError) << "cut at " << cut;
  }
  write_bytes(dir / "trailing.bin", good + "junk");
  EXPECT_THROW(load_tensor_archive(dir / "trailing.bin"), ModelFileError);
  // An absurd dimension must not allocate: patch the first dim to 2^40.
  std::string absurd = good;
  const auto meta_len = 2;  // "{}"
  const size_t dim_offset = 4 + 4 + 8 + meta_len + 4 + 8 + 1 + 4;
  std::uint64_t huge = std::uint64_t{1} << 40;
  std::memcpy(absurd.data() + dim_offset, &huge, 8);
  write_bytes(dir / "absurd.bin", absurd);
  try {
    load_tensor_archive(dir / "absurd.bin");
    FAIL();
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("absurd"), std::string::npos) << e.what();
  }
}

// Which classes each image of a partly labelled dataset labels: a `metadata.csv` with a `file`
// column (the image path, matched by file name) and a `labelled_classes` column ("door",
// "window", "door+window"). An image's boxes of a class it does not label say nothing about that
// class, so evaluation (and training) skip the class there.
#pragma once
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace startle::detector {

struct LabelledClasses {
  std::map<std::string, std::set<std::string>> by_image;  // image file name → classes it labels
  std::filesystem::path file;

  // Throws DetectorError naming the metadata file when `image` has no row.
  const std::set<std::string>& of(const std::filesystem::path& image) const;
};

// `known`: the class names the labels use; a labelled class outside them, a missing column, a
// duplicate image or an empty cell throws DetectorError naming the file and line.
LabelledClasses read_labelled_classes(const std::filesystem::path& metadata_csv, const std::vector<std::string>& known);

}  // namespace startle::detector

// Imports a folder of BVH files (recursively) into motion clips, optionally labelled from a
// metadata CSV with `file` and `label` columns (and `actor`), as the MPI EBMDB set ships it.
// Everything is converted in memory first so a caller can refuse to write anything on error.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "models/motion/bvh_import.hpp"
#include "models/motion/motion_clip.hpp"

namespace startle::motion {

struct BvhDirOptions {
  BvhImportOptions clip;           // its fear_class/subject are overridden per file as below
  std::string fear_class;          // every clip's class; empty: the metadata label
  std::filesystem::path metadata;  // optional CSV; empty: no labels
};

struct SkippedBvh {
  std::string file;    // relative to the imported folder
  std::string reason;
};

struct BvhDirImport {
  std::vector<MotionClip> clips;   // sorted by relative path; id = file stem (unique)
  std::vector<SkippedBvh> skipped; // listed in the metadata's folder but not in its rows
};

// Every *.bvh (any case) under `dir`. With metadata, a clip's subject is its `actor` (else
// "unknown"), its source "bvh:<relative path> label=<label>", and a file the CSV does not list
// is skipped (reported, not an error) so a CSV can select a subset. Throws MotionDataError (with
// file and line for malformed BVH) on the first bad file, on two files with the same stem, or
// when there is no BVH at all; study::CsvError for a malformed CSV.
BvhDirImport import_bvh_dir(const std::filesystem::path& dir, const BvhDirOptions& options);

}  // namespace startle::motion

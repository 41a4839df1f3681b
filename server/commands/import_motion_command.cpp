// `startle import motion --bvh DIR --out DIR [--fear-class NAME] [--label-from-metadata CSV]
// [--unit-scale S] [--drop-first-frame] [--fps F] [--up y|z] [--joint SLOT=NAME]… [--json]`:
// converts every BVH under DIR into motion clip JSON files (<out>/<file stem>.json). A run that
// fails on any file writes nothing.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <unistd.h>

#include "models/motion/bvh_import_dir.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"

namespace {

namespace fs = std::filesystem;

struct ImportMotionOptions {
  std::string bvh, out, fear_class, metadata, up = "y";
  std::vector<std::string> joints;
  double unit_scale = 0.01, fps = 0.0;
  bool drop_first_frame = false, json = false;
};

// Writes into a hidden staging folder inside `out` and only then renames the files into place,
// so an I/O failure halfway leaves no partial set behind (renames within a folder are atomic).
void write_clip_set(const fs::path& out, const std::vector<startle::motion::MotionClip>& clips) {
  const bool out_existed = fs::exists(out);
  fs::create_directories(out);
  const fs::path staging = out / (".import-motion-" + std::to_string(::getpid()));
  try {
    fs::remove_all(staging);
    fs::create_directory(staging);
    for (const auto& c : clips) startle::motion::write_motion_clip(staging / (c.id + ".json"), c);
    for (const auto& c : clips) fs::rename(staging / (c.id + ".json"), out / (c.id + ".json"));
    fs::remove(staging);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staging, ec);
    if (!out_existed) fs::remove(out, ec);  // only succeeds when empty
    throw;
  }
}

int run(const ImportMotionOptions& o) {
  using namespace startle;
  const auto start = std::chrono::steady_clock::now();
  motion::BvhDirOptions options;
  options.clip.unit_scale = o.unit_scale;
  options.clip.drop_first_frame = o.drop_first_frame;
  options.clip.fps = o.fps;
  options.clip.up = o.up == "z" ? motion::BvhUpAxis::z : motion::BvhUpAxis::y;
  for (const auto& j : o.joints) {
    const auto eq = j.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == j.size())
      throw cli::UsageError("--joint expects SLOT=JointName, got '" + j + "'");
    try {
      motion::set_bvh_joint_name(options.clip.joints, j.substr(0, eq), j.substr(eq + 1));
    } catch (const std::invalid_argument& e) {
      throw cli::UsageError(std::string("--joint: ") + e.what());
    }
  }
  options.fear_class = o.fear_class;
  options.metadata = o.metadata;

  const motion::BvhDirImport imported = motion::import_bvh_dir(o.bvh, options);
  if (imported.clips.empty()) throw std::runtime_error("no clips to import from " + o.bvh + " (every file was skipped)");
  write_clip_set(o.out, imported.clips);

  std::size_t frames = 0;
  std::map<std::string, std::size_t> per_class;
  for (const auto& c : imported.clips) {
    frames += c.frames.size();
    ++per_class[c.fear_class];
  }
  nlohmann::json skipped = nlohmann::json::array();
  for (const auto& s : imported.skipped) {
    std::cerr << "startle: skipped " << s.file << ": " << s.reason << "\n";
    skipped.push_back({{"file", s.file}, {"reason", s.reason}});
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  cli::print_result({{"clips", imported.clips.size()}, {"frames", frames}, {"out", fs::absolute(o.out).string()},
                     {"fear_classes", per_class}, {"skipped", skipped}, {"seconds", seconds}},
                    o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"import", "motion", "Convert BVH motion capture into motion clips",
                                                [](CLI::App& app) {
  auto o = std::make_shared<ImportMotionOptions>();
  app.add_option("--bvh", o->bvh, "folder of *.bvh files (searched recursively)")->required()->check(CLI::ExistingDirectory);
  app.add_option("--out", o->out, "output folder for <file stem>.json motion clips")->required();
  app.add_option("--fear-class", o->fear_class, "fear class of every clip (default: the metadata label)");
  app.add_option("--label-from-metadata", o->metadata,
                 "CSV with 'file' (path relative to --bvh) and 'label' columns, optional 'actor'; unlisted files are skipped")
      ->check(CLI::ExistingFile);
  app.add_option("--unit-scale", o->unit_scale, "metres per BVH unit (0.01 for cm)")->check(CLI::Range(1e-6, 1e3));
  app.add_flag("--drop-first-frame", o->drop_first_frame, "drop frame 0 (a T-pose in many exports, e.g. MPI EBMDB)");
  app.add_option("--fps", o->fps, "resample to this frame rate (default: keep 1 / Frame Time)")->check(CLI::Range(1.0, 1000.0));
  app.add_option("--up", o->up, "the BVH's up axis")->check(CLI::IsMember({"y", "z"}));
  app.add_option("--joint", o->joints,
                 "SLOT=JointName overriding the alias table; slots l_shoulder l_elbow l_wrist r_shoulder r_elbow r_wrist "
                 "l_hip r_hip (repeatable)");
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace

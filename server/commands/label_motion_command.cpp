// `startle label motion --clips DIR --out FILE [--min-real N] [--json]`: sorts recorded motion
// clips into the paper's fear classes with the documented rule (models/motion/fear_class_rule.hpp)
// and writes the labels file `train motion --real DIR --labels FILE` reads. Reports how many clips
// each class gets and which classes stay synthetic-only (fewer than --min-real real clips).
#include <filesystem>
#include <map>
#include <memory>

#include "core/config/config_loader.hpp"
#include "models/motion/fear_labels.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct LabelMotionOptions {
  std::string clips, out, config;
  int min_real = 3;
  bool json = false;
};

int run(const LabelMotionOptions& o) {
  using namespace startle;
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config));
  const auto classes = cfg.at("motion.classes").get<std::vector<std::string>>();
  const auto clips = motion::read_motion_dir(o.clips);
  std::vector<motion::FearLabelRow> rows;
  std::map<std::string, int> per_class;
  std::map<std::string, std::map<std::string, int>> by_source_label;
  for (const auto& name : classes) per_class[name] = 0;
  int unassigned = 0;
  for (const auto& c : clips) {
    motion::FearLabelRow row{c.id, c.subject, motion::classify_fear_motion(c)};
    const std::string& got = row.verdict.fear_class;
    if (got.empty()) {
      ++unassigned;
    } else {
      ++per_class[got];
    }
    ++by_source_label[c.fear_class.empty() ? "(none)" : c.fear_class][got.empty() ? "none" : got];
    rows.push_back(std::move(row));
  }
  const std::filesystem::path out(o.out);
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  motion::write_fear_labels(out, rows);
  nlohmann::json synthetic_only = nlohmann::json::array();
  for (const auto& name : classes)
    if (per_class[name] < o.min_real) synthetic_only.push_back(name);
  cli::print_result({{"clips", clips.size()}, {"per_class", per_class}, {"unassigned", unassigned},
                     {"synthetic_only", synthetic_only}, {"min_real", o.min_real},
                     {"by_source_label", by_source_label}, {"out", std::filesystem::absolute(out).string()}},
                    o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"label", "motion", "Sort motion clips into the fear classes (labels file)",
                                                [](CLI::App& app) {
  auto o = std::make_shared<LabelMotionOptions>();
  app.add_option("--clips", o->clips, "folder of motion clip JSON files (e.g. from import motion)")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--out", o->out, "labels CSV to write")->required();
  app.add_option("--min-real", o->min_real, "classes with fewer real clips are reported synthetic-only")
      ->check(CLI::Range(1, 100000));
  app.add_option("--config", o->config, "config file (motion.classes)")->check(CLI::ExistingFile);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace

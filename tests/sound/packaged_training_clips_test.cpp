// models/sound/packaged: Debian-packaged laughs that `startle train sound` can learn from besides
// ../shared/data/sounds (an opt-in recipe; the shipped model does not use it). The list must index
// cleanly, state every licence, and leave out the packages the shipped scenarios play, so that a
// model trained with it is still measured by the scenarios on sound it never learnt from.
#include <gtest/gtest.h>

#include <regex>
#include <set>

#include "core/pipeline/scenario.hpp"
#include "models/sound/data/csv_reader.hpp"
#include "models/sound/data/sound_dataset.hpp"
#include "tests/support/test_env.hpp"

using namespace startle;
namespace fs = std::filesystem;

namespace {
fs::path packaged_dir() { return test::source_dir() / "models" / "sound" / "packaged"; }

// "debian:hedgewars-data" -> "hedgewars-data"; scenario sources start "Debian package NAME (".
std::string package_of_source(const std::string& source) {
  static const std::regex debian(R"(^(?:debian:|Debian package )([a-z0-9][a-z0-9.+-]*))");
  std::smatch m;
  return std::regex_search(source, m, debian) ? m[1].str() : std::string();
}
}  // namespace

TEST(PackagedTrainingClips, ListIndexesCleanlyAndStatesEveryLicence) {
  const auto index = sound::data::index_dataset(packaged_dir());
  EXPECT_TRUE(index.skipped.empty()) << index.skipped.front();
  ASSERT_GE(index.records.size(), 20u);
  std::set<std::string> packages, files;
  for (const auto& r : index.records) {
    SCOPED_TRACE(r.file.string());
    EXPECT_EQ(r.file.string().rfind("/usr/share/", 0), 0u) << "read in place where a Debian package installs it";
    EXPECT_EQ(r.label, "laughing");
    const std::string package = package_of_source(r.source);
    EXPECT_FALSE(package.empty()) << "source must name the Debian package: " << r.source;
    packages.insert(package);
    EXPECT_TRUE(files.insert(r.file.string()).second) << "listed twice";
  }
  // Many packages, so the class is not learnt from one game's voice actors.
  EXPECT_GE(packages.size(), 6u);
  const auto table = sound::data::read_csv(packaged_dir() / "metadata.csv");
  const auto c_licence = table.column("license");
  for (const auto& row : table.rows) EXPECT_FALSE(row[c_licence].empty()) << row[0];
}

TEST(PackagedTrainingClips, TheScenariosPackagesAreHeldOut) {
  const auto index = sound::data::index_dataset(packaged_dir());
  std::set<std::string> files;
  std::set<std::pair<std::string, std::string>> class_packages;
  for (const auto& r : index.records) {
    files.insert(r.file.string());
    class_packages.insert({r.label, package_of_source(r.source)});
  }
  for (const auto& s : pipeline::load_scenarios(test::source_dir() / "config" / "scenarios")) {
    SCOPED_TRACE(s.name);
    EXPECT_FALSE(files.count(s.sound_file.string())) << "a scenario's sound is a training clip";
    const std::string package = package_of_source(s.sound_source);
    ASSERT_FALSE(package.empty()) << "the scenario's sound.source must start with 'Debian package NAME'";
    EXPECT_FALSE(class_packages.count({s.sound_class, package})) << package << " trains " << s.sound_class;
  }
}

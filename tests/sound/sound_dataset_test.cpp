// Dataset readers on small generated folders (metadata.csv, ESC-50 and class-folder layouts),
// including corrupt, empty and missing files, which are skipped and counted.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/audio/audio_io.hpp"
#include "models/sound/class_names.hpp"
#include "models/sound/data/csv_reader.hpp"
#include "models/sound/data/sound_dataset.hpp"
#include "tests/support/test_env.hpp"

using namespace startle::sound;
namespace fs = std::filesystem;

namespace {

void write_tone(const fs::path& p, double hz, int rate = 22050, double seconds = 0.5, int channels = 1) {
  startle::audio::AudioClip clip;
  clip.sample_rate = rate;
  clip.channels.assign(channels, std::vector<float>(static_cast<std::size_t>(rate * seconds)));
  for (auto& ch : clip.channels)
    for (std::size_t i = 0; i < ch.size(); ++i) ch[i] = 0.5f * static_cast<float>(std::sin(2 * M_PI * hz * i / rate));
  fs::create_directories(p.parent_path());
  startle::audio::write_wav(p, clip);
}

void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

}  // namespace

TEST(SoundCsv, QuotedFieldsAndCrlf) {
  auto t = data::parse_csv("a,b,c\r\n1,\"x, \"\"y\"\"\",3\r\n\n4,5,6");
  ASSERT_EQ(t.header, (std::vector<std::string>{"a", "b", "c"}));
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][1], "x, \"y\"");
  EXPECT_EQ(t.rows[1][2], "6");
  EXPECT_THROW(data::parse_csv("a,b\n\"open,2\n"), std::runtime_error);
  EXPECT_THROW(t.column("missing"), std::runtime_error);
}

TEST(SoundClassNames, Aliases) {
  EXPECT_EQ(paper_class_names().size(), 14u);
  EXPECT_EQ(to_paper_class("dog").value(), "dog_bark");
  EXPECT_EQ(to_paper_class("femaleScream").value(), "female_scream");
  EXPECT_EQ(to_paper_class("door_wood_knock").value(), "door_wood_knock");
  EXPECT_EQ(to_paper_class("Crying Baby").value(), "crying_baby");
  EXPECT_FALSE(to_paper_class("piano").has_value());
}

TEST(SoundDataset, RecordingGroups) {
  EXPECT_EQ(data::recording_group("karoldvl/ESC-10", "a.ogg", "ESC-50 1-211527-A-20 (ESC-10)"), "freesound:211527");
  EXPECT_EQ(data::recording_group("karoldvl/ESC-10", "b.ogg", "ESC-50 1-211527-B-20 (ESC-10)"), "freesound:211527");
  EXPECT_EQ(data::recording_group("x/y", "s.wav", "UrbanSound8K 100032-3-0-0"), "freesound:100032");
  EXPECT_EQ(data::recording_group("x/y", "t.wav", "freesound:169810 name_0"), "freesound:169810");
  EXPECT_EQ(data::recording_group("v/s", "sneeze_template.wav", "window 3"), "v/s:sneeze_template.wav");
}

TEST(SoundDataset, MetadataCsvWithCorruptFiles) {
  const auto dir = startle::test::scratch_dir("sound-metadata");
  write_tone(dir / "dog_bark/a.wav", 440);
  write_tone(dir / "dog_bark/b.wav", 450, 16000, 0.3, 2);  // stereo: mono-mixed
  write_tone(dir / "siren/c.wav", 900, 44100);
  write_tone(dir / "_background/n.wav", 100);
  write_text(dir / "siren/corrupt.wav", "RIFF\x10\x00\x00\x00WAVEgarbage");
  write_text(dir / "siren/empty.flac", "");
  write_text(dir / "metadata.csv",
             "file,class,source_repo,source_path,original_id,duration_s,license\n"
             "dog_bark/a.wav,dog_bark,r/one,x/a.wav,a,0.5,\"MIT, (c) someone\"\n"
             "dog_bark/b.wav,dog,r/one,x/b.wav,ESC-50 1-5-A-0,0.3,CC\n"
             "siren/c.wav,siren,r/two,c.wav,c,0.5,CC\n"
             "siren/corrupt.wav,siren,r/two,d.wav,d,0.5,CC\n"
             "siren/empty.flac,siren,r/two,e.wav,e,0.5,CC\n"
             "siren/missing.wav,siren,r/two,f.wav,f,0.5,CC\n"
             "piano/p.wav,piano,r/two,p.wav,p,0.5,CC\n"
             "too,few\n"
             "_background/n.wav,_background,r/three,n.wav,n,0.5,MIT\n");
  const auto index = data::index_dataset(dir);
  EXPECT_EQ(index.records.size(), 7u);
  EXPECT_EQ(index.skipped.size(), 2u);  // "piano" and the short row
  EXPECT_EQ(index.records[1].label, "dog_bark");
  EXPECT_EQ(index.records[1].group, "freesound:5");
  EXPECT_EQ(index.records[0].source, "r/one");
  const auto loaded = data::load_dataset(index, 16000);
  EXPECT_EQ(loaded.clips.size(), 3u);
  EXPECT_EQ(loaded.background.size(), 1u);
  EXPECT_EQ(loaded.skipped.size(), 5u);  // 2 index problems + corrupt + empty + missing
  EXPECT_NEAR(static_cast<double>(loaded.clips[0].samples.size()), 8000.0, 2.0);  // 0.5 s resampled 22.05k -> 16k
  EXPECT_NEAR(static_cast<double>(loaded.clips[2].samples.size()), 8000.0, 2.0);
}

// A metadata.csv row may name a file by its absolute path: models/sound/packaged lists clips that
// Debian packages install, read where the package put them (nothing is copied).
TEST(SoundDataset, MetadataCsvReadsAbsolutePathsInPlace) {
  const auto elsewhere = startle::test::scratch_dir("sound-installed") / "usr/share/game/laugh.wav";
  write_tone(elsewhere, 300, 22050, 0.5);
  const auto dir = startle::test::scratch_dir("sound-packaged-list");
  write_text(dir / "metadata.csv",
             "file,class,source_repo,source_path,original_id,duration_s,license\n" + elsewhere.string() +
                 ",laughing,debian:somegame-data," + elsewhere.string() + ",game/laugh.wav,0.5,GPL-2+\n");
  const auto index = data::index_dataset(dir);
  ASSERT_EQ(index.records.size(), 1u);
  EXPECT_EQ(index.records[0].file, elsewhere);
  EXPECT_EQ(index.records[0].source, "debian:somegame-data");
  const auto loaded = data::load_dataset(index, 16000);
  ASSERT_EQ(loaded.clips.size(), 1u);
  EXPECT_NEAR(static_cast<double>(loaded.clips[0].samples.size()), 8000.0, 2.0);
}

TEST(SoundDataset, Esc50Layout) {
  const auto dir = startle::test::scratch_dir("sound-esc50");
  write_tone(dir / "audio/1-100-A-0.wav", 300, 44100);
  write_tone(dir / "audio/1-100-B-0.wav", 310, 44100);
  write_tone(dir / "audio/2-200-A-42.wav", 800, 44100);
  write_tone(dir / "audio/3-300-A-1.wav", 800, 44100);
  write_text(dir / "meta/esc50.csv",
             "filename,fold,target,category,esc10,src_file,take\n"
             "1-100-A-0.wav,1,0,dog,True,100,A\n"
             "1-100-B-0.wav,1,0,dog,True,100,B\n"
             "2-200-A-42.wav,2,42,siren,False,200,A\n"
             "3-300-A-1.wav,3,1,rooster,False,300,A\n"
             "4-400-A-19.wav,4,19,thunderstorm,False,400,A\n");
  const auto index = data::index_dataset(dir);
  ASSERT_EQ(index.records.size(), 4u);  // rooster is not a paper class
  EXPECT_EQ(index.records[0].label, "dog_bark");
  EXPECT_EQ(index.records[0].group, index.records[1].group);
  EXPECT_EQ(index.records[2].label, "siren");
  const auto loaded = data::load_dataset(index, 16000);
  EXPECT_EQ(loaded.clips.size(), 3u);
  EXPECT_EQ(loaded.skipped.size(), 1u);  // the thunderstorm file does not exist
}

TEST(SoundDataset, ClassFolderLayout) {
  const auto dir = startle::test::scratch_dir("sound-folders");
  write_tone(dir / "femaleScream/x1.wav", 1200);
  write_tone(dir / "baby/y.wav", 500);
  write_tone(dir / "piano/z.wav", 262);
  const auto index = data::index_dataset(dir);
  ASSERT_EQ(index.records.size(), 2u);
  EXPECT_EQ(index.records[0].label, "crying_baby");
  EXPECT_EQ(index.records[1].label, "female_scream");
  EXPECT_THROW(data::index_dataset(dir / "nope"), std::runtime_error);
  const auto empty = startle::test::scratch_dir("sound-empty");
  EXPECT_THROW(data::index_dataset(empty), std::runtime_error);
}

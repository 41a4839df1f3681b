// Training options from the command line (`--option KEY=VALUE`), and cross-validation that gives
// the same answer whether its folds train one after another or on parallel threads.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "models/sound/eval/cross_validation.hpp"
#include "models/sound/train/train_options_json.hpp"

using namespace startle::sound;

TEST(SoundTrainOptions, OverridesReachTheOptionsAndTheRecord) {
  train::TrainOptions o;
  train::apply_train_option_overrides(o, {"augment.pitch_probability=0", "dropout=0.35", "arch.channels=[8,16,32,32]", "max_epochs=7", "frontend.n_mels=96"});
  EXPECT_EQ(o.augment.pitch_probability, 0.0);
  EXPECT_EQ(o.dropout, 0.35);
  EXPECT_EQ(o.arch.channels, (std::vector<int>{8, 16, 32, 32}));
  EXPECT_EQ(o.max_epochs, 7);
  EXPECT_EQ(o.frontend.mel.n_mels, 96);
  EXPECT_EQ(o.frontend.mel.hop, default_sound_mel().hop);  // untouched
  EXPECT_EQ(o.augment.stretch_probability, train::AugmentOptions{}.stretch_probability);  // untouched
  const auto j = train::train_options_to_json(o);
  EXPECT_EQ(j.at("augment").at("pitch_probability"), 0.0);
  EXPECT_EQ(j.at("dropout"), 0.35);
  EXPECT_EQ(j.at("arch").at("channels").size(), 4u);
}

TEST(SoundTrainOptions, BadOverridesAreRejectedAndChangeNothing) {
  train::TrainOptions o;
  const auto before = train::train_options_to_json(o);
  EXPECT_THROW(train::apply_train_option_overrides(o, {"augment.no_such_option=1"}), std::invalid_argument);
  EXPECT_THROW(train::apply_train_option_overrides(o, {"augment.time_masks=0.5"}), std::invalid_argument);  // integer
  EXPECT_THROW(train::apply_train_option_overrides(o, {"dropout=high"}), std::invalid_argument);
  EXPECT_THROW(train::apply_train_option_overrides(o, {"augment=3"}), std::invalid_argument);  // a group
  EXPECT_THROW(train::apply_train_option_overrides(o, {"arch.channels=8"}), std::invalid_argument);
  EXPECT_THROW(train::apply_train_option_overrides(o, {"no_equals_sign"}), std::invalid_argument);
  EXPECT_THROW(train::apply_train_option_overrides(o, {"frontend.hop=0"}), std::invalid_argument);  // front end validated
  EXPECT_THROW(train::apply_train_option_overrides(o, {"frontend.band_mean=[1]"}), std::invalid_argument);  // learnt, not an option
  EXPECT_THROW(train::apply_train_option_overrides(o, {"dropout=0.1", "bogus=2"}), std::invalid_argument);
  EXPECT_EQ(train::train_options_to_json(o), before);
}

namespace {

// Two classes of generated log-mel clips (a band of energy low or high), 3 clips per recording.
eval::PreparedData tiny_data(const FrontendConfig& f) {
  eval::PreparedData d;
  d.coverage.covered = {"siren", "clapping"};
  std::mt19937 rng(3);
  std::normal_distribution<float> nd(0, 3);
  for (int i = 0; i < 30; ++i) {
    train::FeatureClip c;
    c.label = i % 2;
    c.group = "rec" + std::to_string(i / 3);
    c.source = "generated";
    c.file = "clip" + std::to_string(i);
    c.log_mel_db = Eigen::MatrixXf::Constant(f.mel.n_mels, f.window_frames + 6, -70.0f);
    const int band = c.label == 0 ? 3 : 11;
    for (int t = 0; t < c.log_mel_db.cols(); ++t)
      for (int b = band; b < band + 3; ++b) c.log_mel_db(b, t) = -20.0f + nd(rng);
    d.clips.push_back(std::move(c));
  }
  return d;
}

}  // namespace

TEST(SoundCrossValidation, ParallelFoldsGiveTheSameResultAsSequentialOnes) {
  train::TrainOptions o;
  o.frontend.mel.n_mels = 16;
  o.frontend.window_frames = 24;
  o.frontend.hop_frames = 12;
  o.arch.channels = {4, 6, 8};
  o.arch.dense_units = 8;
  o.max_epochs = 3;
  o.batch_size = 8;
  o.samples_per_epoch = 32;
  o.augment.reverb_probability = 0;
  const auto data = tiny_data(o.frontend);
  const auto one = eval::cross_validate(data, o, 3, {}, 1);
  const auto two = eval::cross_validate(data, o, 3, {}, 2);
  ASSERT_EQ(one.predictions.size(), data.clips.size());
  ASSERT_EQ(two.predictions.size(), one.predictions.size());
  for (std::size_t i = 0; i < one.predictions.size(); ++i) {
    EXPECT_EQ(one.predictions[i].file, two.predictions[i].file);
    EXPECT_EQ(one.predictions[i].probs, two.predictions[i].probs) << one.predictions[i].file;
  }
  EXPECT_EQ(one.fold_sizes, two.fold_sizes);
  EXPECT_EQ(one.fold_accuracy, two.fold_accuracy);
}

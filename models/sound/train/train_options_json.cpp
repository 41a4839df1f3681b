#include "models/sound/train/train_options_json.hpp"

#include <stdexcept>

#include "core/config/config_loader.hpp"

namespace startle::sound::train {

using nlohmann::json;

namespace {

json augment_to_json(const AugmentOptions& a) {
  return {{"mix_probability", a.mix_probability},
          {"snr_min_db", a.snr_min_db},
          {"snr_max_db", a.snr_max_db},
          {"synthetic_noise_share", a.synthetic_noise_share},
          {"eq_max_db", a.eq_max_db},
          {"reverb_probability", a.reverb_probability},
          {"rt60_max_s", a.rt60_max_s},
          {"time_masks", a.time_masks},
          {"time_mask_max", a.time_mask_max},
          {"freq_masks", a.freq_masks},
          {"freq_mask_max", a.freq_mask_max},
          {"stretch_probability", a.stretch_probability},
          {"stretch_max", a.stretch_max},
          {"pitch_probability", a.pitch_probability},
          {"pitch_max_bands", a.pitch_max_bands},
          {"mixup_probability", a.mixup_probability},
          {"mixup_max_rel_db", a.mixup_max_rel_db},
          {"bandlimit_probability", a.bandlimit_probability},
          {"bandlimit_min_hz", a.bandlimit_min_hz}};
}

// Same keys and the same kind of value (number / boolean / array) as the defaults, recursively.
void check_shape(const json& reference, const json& patched, const std::string& path) {
  for (const auto& [key, value] : patched.items()) {
    const std::string name = path.empty() ? key : path + "." + key;
    if (!reference.contains(key)) throw std::invalid_argument("unknown training option '" + name + "'");
    const auto& ref = reference.at(key);
    if (ref.is_object()) {
      if (!value.is_object()) throw std::invalid_argument("training option '" + name + "' is a group, not a value");
      check_shape(ref, value, name);
    } else if (ref.is_number() != value.is_number() || ref.is_array() != value.is_array() || ref.is_boolean() != value.is_boolean()) {
      throw std::invalid_argument("training option '" + name + "' must be " + (ref.is_array() ? "an array" : ref.is_number() ? "a number" : "a boolean") +
                                  ", got " + value.dump());
    } else if (ref.is_number_integer() && !value.is_number_integer()) {
      throw std::invalid_argument("training option '" + name + "' must be an integer, got " + value.dump());
    }
  }
}

template <typename T>
void read(const json& j, const char* key, T& out) {
  out = j.at(key).get<T>();
}

// The front end without its band statistics (those are learnt from the training clips).
json frontend_options_to_json(const FrontendConfig& f) {
  json j = frontend_to_json(f);
  j.erase("band_mean");
  j.erase("band_std");
  return j;
}

}  // namespace

json train_options_to_json(const TrainOptions& o) {
  return {{"seed", o.seed},
          {"max_epochs", o.max_epochs},
          {"patience", o.patience},
          {"batch_size", o.batch_size},
          {"samples_per_epoch", o.samples_per_epoch},
          {"adam", {{"lr", o.adam.lr}, {"beta1", o.adam.beta1}, {"beta2", o.adam.beta2}, {"eps", o.adam.eps}, {"weight_decay", o.adam.weight_decay}}},
          {"final_lr_fraction", o.final_lr_fraction},
          {"dropout", o.dropout},
          {"val_fraction", o.val_fraction},
          {"background_share", o.background_share},
          {"background_weight", o.background_weight},
          {"min_clips", o.min_clips},
          {"min_recordings", o.min_recordings},
          {"augment", augment_to_json(o.augment)},
          {"arch", {{"channels", o.arch.channels}, {"dense_units", o.arch.dense_units}, {"leaky_slope", o.arch.leaky_slope}}},
          {"frontend", frontend_options_to_json(o.frontend)}};
}

void apply_train_option_overrides(TrainOptions& o, const std::vector<std::string>& assignments) {
  if (assignments.empty()) return;
  const json reference = train_options_to_json(o);
  json j = reference;
  for (const auto& a : assignments) {
    try {
      config::apply_override(j, a);
    } catch (const std::exception& e) {
      throw std::invalid_argument("bad training option '" + a + "': " + e.what());
    }
  }
  check_shape(reference, j, "");
  TrainOptions out = o;
  read(j, "seed", out.seed);
  read(j, "max_epochs", out.max_epochs);
  read(j, "patience", out.patience);
  read(j, "batch_size", out.batch_size);
  read(j, "samples_per_epoch", out.samples_per_epoch);
  const auto& adam = j.at("adam");
  read(adam, "lr", out.adam.lr);
  read(adam, "beta1", out.adam.beta1);
  read(adam, "beta2", out.adam.beta2);
  read(adam, "eps", out.adam.eps);
  read(adam, "weight_decay", out.adam.weight_decay);
  read(j, "final_lr_fraction", out.final_lr_fraction);
  read(j, "dropout", out.dropout);
  read(j, "val_fraction", out.val_fraction);
  read(j, "background_share", out.background_share);
  read(j, "background_weight", out.background_weight);
  read(j, "min_clips", out.min_clips);
  read(j, "min_recordings", out.min_recordings);
  const auto& a = j.at("augment");
  auto& oa = out.augment;
  read(a, "mix_probability", oa.mix_probability);
  read(a, "snr_min_db", oa.snr_min_db);
  read(a, "snr_max_db", oa.snr_max_db);
  read(a, "synthetic_noise_share", oa.synthetic_noise_share);
  read(a, "eq_max_db", oa.eq_max_db);
  read(a, "reverb_probability", oa.reverb_probability);
  read(a, "rt60_max_s", oa.rt60_max_s);
  read(a, "time_masks", oa.time_masks);
  read(a, "time_mask_max", oa.time_mask_max);
  read(a, "freq_masks", oa.freq_masks);
  read(a, "freq_mask_max", oa.freq_mask_max);
  read(a, "stretch_probability", oa.stretch_probability);
  read(a, "stretch_max", oa.stretch_max);
  read(a, "pitch_probability", oa.pitch_probability);
  read(a, "pitch_max_bands", oa.pitch_max_bands);
  read(a, "mixup_probability", oa.mixup_probability);
  read(a, "mixup_max_rel_db", oa.mixup_max_rel_db);
  read(a, "bandlimit_probability", oa.bandlimit_probability);
  read(a, "bandlimit_min_hz", oa.bandlimit_min_hz);
  const auto& arch = j.at("arch");
  read(arch, "channels", out.arch.channels);
  read(arch, "dense_units", out.arch.dense_units);
  read(arch, "leaky_slope", out.arch.leaky_slope);
  out.frontend = frontend_from_json(j.at("frontend"));  // validates it
  o = out;
}

}  // namespace startle::sound::train

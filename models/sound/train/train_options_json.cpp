#include "models/sound/train/train_options_json.hpp"

#include <stdexcept>
#include <type_traits>

#include "core/config/config_loader.hpp"

namespace startle::sound::train {

using nlohmann::json;

namespace {

// Every option once, by its JSON name: `visit(group, name, member)` is called for each field, so
// writing and reading the options share one list. `group` is "" for top-level fields.
template <typename Options, typename Visit>
void for_each_option(Options& o, Visit&& visit) {
  visit("", "seed", o.seed);
  visit("", "max_epochs", o.max_epochs);
  visit("", "patience", o.patience);
  visit("", "batch_size", o.batch_size);
  visit("", "samples_per_epoch", o.samples_per_epoch);
  visit("adam", "lr", o.adam.lr);
  visit("adam", "beta1", o.adam.beta1);
  visit("adam", "beta2", o.adam.beta2);
  visit("adam", "eps", o.adam.eps);
  visit("adam", "weight_decay", o.adam.weight_decay);
  visit("", "final_lr_fraction", o.final_lr_fraction);
  visit("", "dropout", o.dropout);
  visit("", "val_fraction", o.val_fraction);
  visit("", "background_share", o.background_share);
  visit("", "background_weight", o.background_weight);
  visit("", "min_clips", o.min_clips);
  visit("", "min_recordings", o.min_recordings);
  auto& a = o.augment;
  visit("augment", "mix_probability", a.mix_probability);
  visit("augment", "snr_min_db", a.snr_min_db);
  visit("augment", "snr_max_db", a.snr_max_db);
  visit("augment", "synthetic_noise_share", a.synthetic_noise_share);
  visit("augment", "eq_max_db", a.eq_max_db);
  visit("augment", "reverb_probability", a.reverb_probability);
  visit("augment", "rt60_max_s", a.rt60_max_s);
  visit("augment", "time_masks", a.time_masks);
  visit("augment", "time_mask_max", a.time_mask_max);
  visit("augment", "freq_masks", a.freq_masks);
  visit("augment", "freq_mask_max", a.freq_mask_max);
  visit("augment", "stretch_probability", a.stretch_probability);
  visit("augment", "stretch_max", a.stretch_max);
  visit("augment", "pitch_probability", a.pitch_probability);
  visit("augment", "pitch_max_bands", a.pitch_max_bands);
  visit("augment", "mixup_probability", a.mixup_probability);
  visit("augment", "mixup_max_rel_db", a.mixup_max_rel_db);
  visit("augment", "bandlimit_probability", a.bandlimit_probability);
  visit("augment", "bandlimit_min_hz", a.bandlimit_min_hz);
  visit("arch", "channels", o.arch.channels);
  visit("arch", "dense_units", o.arch.dense_units);
  visit("arch", "leaky_slope", o.arch.leaky_slope);
}

const json& group_of(const json& j, const char* group) { return *group ? j.at(group) : j; }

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

// The front end without its band statistics (those are learnt from the training clips).
json frontend_options_to_json(const FrontendConfig& f) {
  json j = frontend_to_json(f);
  j.erase("band_mean");
  j.erase("band_std");
  return j;
}

}  // namespace

json train_options_to_json(const TrainOptions& o) {
  json j = json::object();
  for_each_option(o, [&](const char* group, const char* name, const auto& value) { (*group ? j[group] : j)[name] = value; });
  j["frontend"] = frontend_options_to_json(o.frontend);
  return j;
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
  for_each_option(out, [&](const char* group, const char* name, auto& value) {
    value = group_of(j, group).at(name).get<std::remove_reference_t<decltype(value)>>();
  });
  out.frontend = frontend_from_json(j.at("frontend"));  // validates it
  o = out;
}

}  // namespace startle::sound::train

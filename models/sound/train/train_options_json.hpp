// TrainOptions as JSON: recorded in every trained model's metadata (so a model says exactly how it
// was made) and patched from the command line (`startle train sound --option augment.pitch_probability=0`)
// so a lab can try a recipe without recompiling. The front end (mel bands, hop, window) is one of
// the options; its band statistics are not (they are learnt from the training clips).
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "models/sound/train/sound_trainer.hpp"

namespace startle::sound::train {

nlohmann::json train_options_to_json(const TrainOptions& o);

// Applies "a.b=value" assignments (value read as JSON, else as a string) to `o`. An unknown key or
// a value of the wrong type throws std::invalid_argument naming the key.
void apply_train_option_overrides(TrainOptions& o, const std::vector<std::string>& assignments);

}  // namespace startle::sound::train

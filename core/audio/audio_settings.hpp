// The `audio` config section as plain structs (mic geometry, watcher/onset/DOA parameters,
// suppressor), converted once at the edge so the rest of core/audio never sees JSON.
#pragma once
#include <nlohmann/json.hpp>

#include "core/audio/mic_array.hpp"
#include "core/audio/noise_suppressor.hpp"
#include "core/audio/sound_watcher.hpp"

namespace startle::audio {

struct AudioSettings {
  MicArray mics = MicArray::nao_default();
  WatcherConfig watcher;
};

// `section` is the validated `audio` object (defaults filled by the schema); missing keys keep
// the struct defaults. Throws AudioError on values the structs reject.
AudioSettings audio_settings_from_json(const nlohmann::json& section);

}  // namespace startle::audio

// Speech for SimRobot: renders text to a WAV file with the espeak-ng program (no shell; the
// text is passed as one argument) and reads back the clip's duration.
#pragma once
#include <filesystem>
#include <string>

namespace startle::robot {

struct EspeakOptions {
  std::string program = "espeak-ng";
  std::string voice = "en-us";
  int words_per_minute = 160;
};

// Writes `wav` and returns its duration in seconds; throws std::runtime_error when espeak-ng is
// missing or fails, or the WAV it wrote is unreadable.
double render_speech(const std::string& text, const std::filesystem::path& wav, const EspeakOptions& options = {});

// Duration of a PCM RIFF/WAVE file from its header (fmt + data chunks); throws on a malformed file.
double wav_duration_s(const std::filesystem::path& wav);

}  // namespace startle::robot

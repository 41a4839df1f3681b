// Lists the labelled clips of a sound dataset folder (../shared/data/sounds layout: one
// sub-folder per class, `_background/` for non-events) for the evaluations.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace startle::audio {

struct DatasetClip {
  std::filesystem::path path;
  std::string label;  // the sub-folder name
};

// `dir` may be the sounds folder itself or a data root containing `sounds/`. Sorted by path.
// Throws AudioError if the folder does not exist or holds no audio files.
std::vector<DatasetClip> list_dataset_clips(const std::filesystem::path& dir, bool background);

// Index of the first sample where the signal's 5 ms frame level comes within `below_peak_db`
// of its loudest 5 ms frame: where the (main) sound starts, for clips without onset labels.
std::size_t main_onset_sample(const std::vector<float>& mono, int sample_rate, double below_peak_db = 20.0);

}  // namespace startle::audio

namespace startle::audio {

// Ground-truth onset of a clean (noise-free) sound that will sit on a background of
// `background_dbfs` RMS: the first 5 ms frame (frames aligned to sample 0) at least `loud_db`
// above the background, then back along the centred 1 ms power envelope, from that frame's
// first loud sample, to where the sound emerged `emerge_db` above the background (dips below
// that level shorter than `max_gap_s` do not end the sound). Returns mono.size() if the sound
// never gets that loud.
std::size_t loud_onset_sample(const std::vector<float>& mono, int sample_rate, double background_dbfs, double loud_db,
                              double emerge_db = 5.0, double max_gap_s = 0.001);

}  // namespace startle::audio

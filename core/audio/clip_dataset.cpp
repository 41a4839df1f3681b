#include "core/audio/clip_dataset.hpp"

#include <algorithm>
#include <cmath>

#include "core/audio/audio_error.hpp"

namespace startle::audio {

std::vector<DatasetClip> list_dataset_clips(const std::filesystem::path& dir_in, bool background) {
  namespace fs = std::filesystem;
  fs::path dir = dir_in;
  std::error_code ec;
  if (fs::is_directory(dir / "sounds", ec)) dir /= "sounds";
  if (!fs::is_directory(dir, ec)) throw AudioError(dir.string() + ": not a directory");
  std::vector<DatasetClip> out;
  for (const auto& class_dir : fs::directory_iterator(dir, ec)) {
    if (!class_dir.is_directory()) continue;
    const std::string label = class_dir.path().filename().string();
    if ((label == "_background") != background) continue;
    for (const auto& f : fs::directory_iterator(class_dir.path(), ec)) {
      std::string ext = f.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      if (f.is_regular_file() && (ext == ".flac" || ext == ".wav" || ext == ".ogg")) out.push_back({f.path(), label});
    }
  }
  std::sort(out.begin(), out.end(), [](const DatasetClip& a, const DatasetClip& b) { return a.path < b.path; });
  if (out.empty()) throw AudioError(dir.string() + ": no " + (background ? "background" : "labelled") + " audio clips found");
  return out;
}

std::size_t main_onset_sample(const std::vector<float>& mono, int sample_rate, double below_peak_db) {
  if (mono.empty() || sample_rate <= 0) throw AudioError("main_onset_sample: empty signal");
  const auto frame = static_cast<std::size_t>(std::max(1, sample_rate / 200));
  std::vector<double> level;
  for (std::size_t s = 0; s < mono.size(); s += frame) {
    double p = 0;
    const std::size_t e = std::min(mono.size(), s + frame);
    for (std::size_t i = s; i < e; ++i) p += double(mono[i]) * mono[i];
    level.push_back(10 * std::log10(p / static_cast<double>(e - s) + 1e-20));
  }
  const double peak = *std::max_element(level.begin(), level.end());
  for (std::size_t i = 0; i < level.size(); ++i)
    if (level[i] >= peak - below_peak_db) return i * frame;
  return 0;
}

}  // namespace startle::audio

namespace startle::audio {

std::size_t loud_onset_sample(const std::vector<float>& x, int rate, double background_dbfs, double loud_db, double emerge_db,
                              double max_gap_s) {
  if (x.empty() || rate <= 0) throw AudioError("loud_onset_sample: empty signal");
  if (!(max_gap_s >= 0 && max_gap_s <= 1)) throw AudioError("loud_onset_sample: max_gap_s must be in [0, 1]");
  const double floor_power = std::pow(10.0, background_dbfs / 10.0);
  const auto frame = static_cast<std::size_t>(std::max(1, rate / 200));
  const auto half = static_cast<long>(std::max(1, rate / 2000));
  std::vector<double> cum(x.size() + 1, 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) cum[i + 1] = cum[i] + double(x[i]) * x[i];
  auto env = [&](long i) {
    const long a = std::max(0L, i - half), b = std::min(static_cast<long>(x.size()), i + half + 1);
    return (cum[static_cast<std::size_t>(b)] - cum[static_cast<std::size_t>(a)]) / static_cast<double>(b - a);
  };
  const double loud = floor_power * std::pow(10.0, loud_db / 10.0);
  std::size_t f = 0;
  for (; f + frame <= x.size(); f += frame)
    if ((cum[f + frame] - cum[f]) / static_cast<double>(frame) >= loud) break;
  if (f + frame > x.size()) return x.size();
  auto t = static_cast<long>(f);
  while (t + 1 < static_cast<long>(f + frame) && env(t) < loud) ++t;
  // Back over the run above the emergence level; dips below it shorter than max_gap (the
  // envelope of a rough sound flickers) do not end the run.
  const double emerge = floor_power * std::pow(10.0, emerge_db / 10.0);
  const auto max_gap = static_cast<long>(std::lround(max_gap_s * rate));
  long start = t;
  for (long i = t - 1, below = 0; i >= 0; --i) {
    if (env(i) >= emerge) {
      start = i;
      below = 0;
    } else if (++below > max_gap) {
      break;
    }
  }
  return static_cast<std::size_t>(start);
}

}  // namespace startle::audio

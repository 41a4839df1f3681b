#include "models/sound/train/sound_trainer.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <stdexcept>

#include "models/sound/builtin_sound_classifier.hpp"
#include "models/sound/class_names.hpp"
#include "models/sound/train/softmax_loss.hpp"
#include "models/sound/train/train_network.hpp"

namespace startle::sound::train {

CoverageDecision decide_coverage(const std::vector<data::Clip>& clips, int min_clips, int min_recordings) {
  std::map<std::string, int> count;
  std::map<std::string, std::set<std::string>> groups;
  for (const auto& c : clips) {
    ++count[c.record.label];
    groups[c.record.label].insert(c.record.group);
  }
  CoverageDecision d;
  for (const auto& name : paper_class_names()) {
    const int n = count.count(name) ? count[name] : 0;
    const int g = groups.count(name) ? static_cast<int>(groups[name].size()) : 0;
    if (n >= min_clips && g >= min_recordings) d.covered.push_back(name);
    else
      d.not_covered.emplace_back(name, std::to_string(n) + " clips from " + std::to_string(g) + " recordings (need " + std::to_string(min_clips) +
                                           " clips from " + std::to_string(min_recordings) + ")");
  }
  return d;
}

std::vector<FeatureClip> compute_features(const std::vector<data::Clip>& clips, const std::vector<std::string>& classes, const FrontendConfig& f) {
  std::vector<FeatureClip> out;
  out.reserve(clips.size());
  for (const auto& c : clips) {
    FeatureClip fc;
    const auto it = std::find(classes.begin(), classes.end(), c.record.label);
    fc.label = it == classes.end() ? -1 : static_cast<int>(it - classes.begin());
    fc.label_name = c.record.label;
    fc.source = c.record.source;
    fc.group = c.record.group;
    fc.file = c.record.file.string();
    fc.log_mel_db = audio::log_mel_spectrogram(c.samples, f.mel);
    out.push_back(std::move(fc));
  }
  return out;
}

std::pair<std::vector<std::size_t>, std::vector<std::size_t>> grouped_validation_split(const std::vector<FeatureClip>& clips, double fraction,
                                                                                      std::uint64_t seed) {
  std::vector<std::size_t> train_idx, val_idx;
  std::map<int, std::map<std::string, std::vector<std::size_t>>> by_class;
  for (std::size_t i = 0; i < clips.size(); ++i) by_class[clips[i].label][clips[i].group].push_back(i);
  std::mt19937 rng(static_cast<std::mt19937::result_type>(seed * 7919 + 17));
  std::set<std::string> val_groups;
  for (auto& [label, groups] : by_class) {
    std::vector<std::string> names;
    std::size_t n = 0;
    for (auto& [g, idx] : groups) {
      names.push_back(g);
      n += idx.size();
    }
    std::shuffle(names.begin(), names.end(), rng);
    const std::size_t target = static_cast<std::size_t>(std::lround(fraction * static_cast<double>(n)));
    std::size_t taken = 0, taken_groups = 0;
    for (const auto& g : names) {
      if (names.size() - taken_groups <= 1 || taken >= target) break;  // always leave a recording to train on
      if (taken + groups[g].size() > target) continue;  // keep big recordings (e.g. one long take) for training
      val_groups.insert(g);
      taken += groups[g].size();
      ++taken_groups;
    }
  }
  for (std::size_t i = 0; i < clips.size(); ++i) (val_groups.count(clips[i].group) ? val_idx : train_idx).push_back(i);
  return {train_idx, val_idx};
}

namespace {

void band_statistics(const std::vector<const FeatureClip*>& clips, FrontendConfig& f) {
  const int m = f.mel.n_mels, w = f.window_frames;
  FrontendConfig raw = f;
  raw.band_mean.clear();
  raw.band_std.clear();
  std::vector<double> s(m, 0.0), s2(m, 0.0);
  double n = 0;
  for (const auto* c : clips)
    for (const auto& win : make_windows(c->log_mel_db, raw)) {
      for (int b = 0; b < m; ++b)
        for (int t = 0; t < w; ++t) {
          const double v = win.values[static_cast<std::size_t>(b) * w + t];
          s[b] += v;
          s2[b] += v * v;
        }
      n += w;
    }
  f.band_mean.assign(m, 0.0f);
  f.band_std.assign(m, 1.0f);
  if (n == 0) return;
  for (int b = 0; b < m; ++b) {
    const double mean = s[b] / n;
    f.band_mean[b] = static_cast<float>(mean);
    f.band_std[b] = static_cast<float>(std::max(1e-3, std::sqrt(std::max(0.0, s2[b] / n - mean * mean))));
  }
}

struct ValScore {
  double balanced_accuracy = 0, nll = 0;
};

ValScore validate(const BuiltinSoundClassifier& model, const std::vector<const FeatureClip*>& val, int n_classes) {
  ValScore v;
  if (val.empty()) return v;
  std::vector<int> correct(n_classes, 0), total(n_classes, 0);
  for (const auto* c : val) {
    const auto p = model.classify_log_mel(c->log_mel_db);
    const int pred = static_cast<int>(std::max_element(p.begin(), p.end()) - p.begin());
    ++total[c->label];
    correct[c->label] += pred == c->label;
    v.nll -= std::log(std::max(1e-7f, p[c->label]));
  }
  int present = 0;
  for (int k = 0; k < n_classes; ++k)
    if (total[k]) {
      v.balanced_accuracy += static_cast<double>(correct[k]) / total[k];
      ++present;
    }
  v.balanced_accuracy /= std::max(1, present);
  v.nll /= static_cast<double>(val.size());
  return v;
}

}  // namespace

TrainResult train_sound_network(const std::vector<FeatureClip>& clips, const std::vector<FeatureClip>& background,
                                const std::vector<std::string>& classes, const TrainOptions& o, const ProgressFn& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  const int n_classes = static_cast<int>(classes.size());
  if (n_classes < 2) throw std::invalid_argument("training needs at least two covered classes");
  for (const auto& c : clips)
    if (c.label < 0 || c.label >= n_classes) throw std::invalid_argument("training clip " + c.file + " has no valid label");
  if (o.batch_size < 1 || o.batch_size > 4096) throw std::invalid_argument("batch_size must be in 1..4096");
  if (o.max_epochs < 1) throw std::invalid_argument("max_epochs must be positive");

  TrainResult result;
  result.classes = classes;
  result.frontend = o.frontend;
  auto [train_idx, val_idx] = o.val_fraction > 0 ? grouped_validation_split(clips, o.val_fraction, o.seed)
                                                 : std::pair<std::vector<std::size_t>, std::vector<std::size_t>>{};
  if (o.val_fraction <= 0) {
    train_idx.resize(clips.size());
    std::iota(train_idx.begin(), train_idx.end(), 0);
  }
  std::vector<const FeatureClip*> train_clips, val_clips;
  for (auto i : train_idx) train_clips.push_back(&clips[i]);
  for (auto i : val_idx) val_clips.push_back(&clips[i]);
  result.train_clips = static_cast<int>(train_clips.size());
  result.val_clips = static_cast<int>(val_clips.size());
  band_statistics(train_clips, result.frontend);
  const FrontendConfig& f = result.frontend;

  // class -> recording -> clips, for class- then recording-balanced sampling.
  std::vector<std::vector<std::vector<const FeatureClip*>>> pools(n_classes);
  {
    std::vector<std::map<std::string, std::vector<const FeatureClip*>>> m(n_classes);
    for (const auto* c : train_clips) m[c->label][c->group].push_back(c);
    for (int k = 0; k < n_classes; ++k) {
      if (m[k].empty()) throw std::invalid_argument("class " + classes[k] + " has no training clips");
      for (auto& [g, v] : m[k]) pools[k].push_back(v);
    }
  }
  std::vector<Eigen::MatrixXf> train_power(clips.size());
  for (auto i : train_idx) train_power[i] = db_to_power(clips[i].log_mel_db);
  std::vector<Eigen::MatrixXf> bg_power;
  for (const auto& b : background) bg_power.push_back(db_to_power(b.log_mel_db));

  nn::CnnArch arch = o.arch;
  arch.n_mels = f.mel.n_mels;
  arch.frames = f.window_frames;
  arch.n_classes = n_classes;
  TrainNetwork<float> net(arch, o.dropout, o.seed);
  Adam<float> adam(net.params(), o.adam);
  std::mt19937 rng(static_cast<std::mt19937::result_type>(o.seed * 2654435761u + 1));
  const double hop_s = static_cast<double>(f.mel.hop) / f.mel.sample_rate;
  const int samples = o.samples_per_epoch > 0 ? o.samples_per_epoch : 2 * static_cast<int>(train_clips.size());
  const int steps = std::max(1, (samples + o.batch_size - 1) / o.batch_size);
  const int m = f.mel.n_mels, w = f.window_frames;

  auto state = net.state();
  std::vector<std::vector<float>> best_state;
  double best_score = -1, best_nll = 1e30;
  std::uniform_real_distribution<double> u(0, 1);
  // A class-k crop: a random recording, a random clip of it, a (stretched) crop and a mel shift.
  auto labelled_crop = [&](int k) {
    const auto& recs = pools[k][std::uniform_int_distribution<std::size_t>(0, pools[k].size() - 1)(rng)];
    const FeatureClip* c = recs[std::uniform_int_distribution<std::size_t>(0, recs.size() - 1)(rng)];
    const int len = stretched_crop_frames(w, o.augment, rng);
    Eigen::MatrixXf crop = resample_frames(random_crop(train_power[static_cast<std::size_t>(c - clips.data())], len, rng), w);
    pitch_perturb(crop, o.augment, rng);
    band_limit(crop, f.mel, o.augment, rng);
    return crop;
  };
  for (int epoch = 1; epoch <= o.max_epochs; ++epoch) {
    const auto t0 = std::chrono::steady_clock::now();
    const double progress_frac = o.max_epochs > 1 ? static_cast<double>(epoch - 1) / (o.max_epochs - 1) : 0.0;
    const double lr = o.adam.lr * (o.final_lr_fraction + (1 - o.final_lr_fraction) * 0.5 * (1 + std::cos(M_PI * progress_frac)));
    double loss_sum = 0;
    int correct = 0, labelled = 0;
    for (int step = 0; step < steps; ++step) {
      Tensor4<float> x(o.batch_size, 1, m, w);
      RowMatrixT<float> targets = RowMatrixT<float>::Zero(o.batch_size, n_classes);
      std::vector<float> weights(o.batch_size, 1.0f);
      std::vector<int> labels(o.batch_size, -1);
      for (int i = 0; i < o.batch_size; ++i) {
        Eigen::MatrixXf crop;
        if (!bg_power.empty() && u(rng) < o.background_share) {
          crop = random_crop(bg_power[std::uniform_int_distribution<std::size_t>(0, bg_power.size() - 1)(rng)], w, rng);
          AugmentOptions no_mix = o.augment;
          no_mix.mix_probability = 0;
          augment_power(crop, {}, hop_s, no_mix, rng);
          targets.row(i).setConstant(1.0f / static_cast<float>(n_classes));
          weights[i] = static_cast<float>(o.background_weight);
        } else {
          const int k = std::uniform_int_distribution<int>(0, n_classes - 1)(rng);
          crop = labelled_crop(k);
          if (u(rng) < o.augment.mixup_probability) {
            // Between-class mix: a second class below the first, targets by power share.
            int k2 = std::uniform_int_distribution<int>(0, n_classes - 2)(rng);
            if (k2 >= k) ++k2;
            Eigen::MatrixXf other = labelled_crop(k2);
            const double p1 = crop.mean(), p2 = other.mean();
            if (p1 > 0 && p2 > 0) {
              const double rel_db = -u(rng) * o.augment.mixup_max_rel_db;
              const double gain = p1 / p2 * std::pow(10.0, rel_db / 10.0);
              crop += static_cast<float>(gain) * other;
              const float share = static_cast<float>(1.0 / (1.0 + std::pow(10.0, rel_db / 10.0)));
              targets(i, k) = share;
              targets(i, k2) = 1.0f - share;
            } else {
              targets(i, k) = 1.0f;
            }
          } else {
            targets(i, k) = 1.0f;
          }
          augment_power(crop, bg_power, hop_s, o.augment, rng);
          labels[i] = k;
        }
        auto input = power_to_input(crop, f);
        spec_augment(input, m, w, o.augment, rng);
        std::copy(input.begin(), input.end(), x.sample(i));
      }
      net.zero_grad();
      const auto logits = net.forward(x, true);
      RowMatrixT<float> dlogits;
      loss_sum += softmax_cross_entropy<float>(logits, targets, weights, dlogits);
      net.backward(dlogits);
      adam.step(lr);
      for (int i = 0; i < o.batch_size; ++i)
        if (labels[i] >= 0) {
          Eigen::Index arg;
          logits.row(i).maxCoeff(&arg);
          correct += static_cast<int>(arg) == labels[i];
          ++labelled;
        }
    }
    EpochRecord rec{epoch, loss_sum / steps, labelled ? static_cast<double>(correct) / labelled : 0.0, 0, 0, lr, 0};
    bool improved = false;
    if (!val_clips.empty()) {
      BuiltinSoundClassifier model(net.to_inference(), f, classes);
      const auto v = validate(model, val_clips, n_classes);
      rec.val_accuracy = v.balanced_accuracy;
      rec.val_nll = v.nll;
      improved = v.balanced_accuracy > best_score + 1e-9 || (std::abs(v.balanced_accuracy - best_score) <= 1e-9 && v.nll < best_nll);
    } else {
      improved = true;  // no validation split: keep the last epoch
    }
    if (improved) {
      best_score = rec.val_accuracy;
      best_nll = rec.val_nll;
      result.best_epoch = epoch;
      result.best_val_accuracy = rec.val_accuracy;
      best_state.clear();
      for (auto* s : state) best_state.push_back(*s);
    }
    rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    result.history.push_back(rec);
    if (progress) progress(rec);
    if (!val_clips.empty() && epoch - result.best_epoch >= o.patience) break;
  }
  for (std::size_t i = 0; i < state.size(); ++i) *state[i] = best_state[i];
  result.weights = net.to_inference();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace startle::sound::train

#include "models/motion/motion_trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "models/motion/arm_features.hpp"

namespace startle::motion {
namespace {

// Adam over one flat parameter vector.
class Adam {
 public:
  Adam(std::size_t n, double lr) : m_(Eigen::VectorXf::Zero(static_cast<Eigen::Index>(n))), v_(m_), lr_(lr) {}
  void set_learning_rate(double lr) { lr_ = lr; }
  void step(Eigen::Map<Eigen::VectorXf> theta, const Eigen::VectorXf& g) {
    ++t_;
    m_ = beta1_ * m_ + (1 - beta1_) * g;
    v_ = beta2_ * v_ + (1 - beta2_) * g.cwiseAbs2();
    const float c1 = static_cast<float>(1 - std::pow(beta1_, t_)), c2 = static_cast<float>(1 - std::pow(beta2_, t_));
    const float lr = static_cast<float>(lr_);
    theta.array() -= lr * (m_.array() / c1) / ((v_.array() / c2).sqrt() + 1e-8f);
  }

 private:
  Eigen::VectorXf m_, v_;
  double lr_;
  float beta1_ = 0.9f, beta2_ = 0.999f;
  int t_ = 0;
};

void check_fear_class(const std::vector<MotionClip>& clips, const std::string& fear_class) {
  for (const auto& c : clips)
    if (c.fear_class != fear_class)
      throw std::invalid_argument("train: clip '" + c.id + "' is of class '" + c.fear_class + "', not '" + fear_class + "'");
}

void init_parameters(const NetShape& n, std::vector<float>& theta, std::mt19937_64& rng) {
  theta.assign(n.param_count(), 0.0f);
  const float r = 1.0f / std::sqrt(static_cast<float>(n.hidden));
  std::uniform_real_distribution<float> lstm_init(-r, r);
  for (std::size_t i = 0; i < 2 * n.lstm_size(); ++i) theta[i] = lstm_init(rng);
  const int H = n.hidden, I = n.input;
  for (std::size_t off : {n.fwd(), n.bwd()}) {
    float* b = theta.data() + off + 4 * H * (I + H);
    for (int j = 0; j < 4 * H; ++j) b[j] = (j >= H && j < 2 * H) ? 1.0f : 0.0f;  // forget gate opens
  }
  std::normal_distribution<float> head_init(0.0f, 0.05f);
  for (std::size_t i = n.head_w(); i < n.head_b(); ++i) theta[i] = head_init(rng);
  const MdnLayout L = n.mdn();
  float* bo = theta.data() + n.head_b();
  // Spread the initial component means so the mixture does not start collapsed.
  std::normal_distribution<float> mu_init(0.0f, 0.05f);
  for (int k = 0; k < L.mixtures; ++k)
    for (int d = 0; d < L.dim; ++d) {
      bo[L.mu(k, d)] = mu_init(rng);
      bo[L.log_sigma(k, d)] = std::log(0.1f);
    }
}

Mat<float> dropout_mask(int hidden, int batch, double drop, std::mt19937_64& rng) {
  std::bernoulli_distribution keep(1.0 - drop);
  const float scale = static_cast<float>(1.0 / (1.0 - drop));
  Mat<float> m(hidden, batch);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = keep(rng) ? scale : 0.0f;
  return m;
}

}  // namespace

MotionNetwork train_motion_network(const std::vector<MotionClip>& clips, const std::string& fear_class,
                                   const TrainOptions& o, TrainReport* report,
                                   const std::function<void(const EpochReport&)>& on_epoch) {
  check_fear_class(clips, fear_class);
  if (clips.size() < 3) throw std::invalid_argument("train: need at least 3 demonstrations of '" + fear_class + "'");
  o.shape.validate();
  if (o.shape.input != kFeatureCount) throw std::invalid_argument("train: input size must be 13");
  if (o.batch < 1 || o.max_epochs < 1 || !(o.learning_rate > 0) || o.recurrent_dropout < 0 || o.recurrent_dropout >= 1 ||
      o.input_noise < 0)
    throw std::invalid_argument("train: bad options");
  const auto t_start = std::chrono::steady_clock::now();
  std::mt19937_64 rng(o.seed);

  // Split by demonstration so no validation window shares frames with a training window.
  std::vector<std::size_t> order(clips.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  if (!o.clip_weights.empty() && o.clip_weights.size() != clips.size())
    throw std::invalid_argument("train: clip_weights must have one weight per clip");
  auto weight = [&](std::size_t i) { return o.clip_weights.empty() ? 1.0 : o.clip_weights[i]; };
  std::size_t n_primary = 0;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    if (!(weight(i) > 0 && weight(i) <= 1)) throw std::invalid_argument("train: clip weights must be in (0, 1]");
    n_primary += weight(i) >= 1.0;
  }
  // With fewer than 3 primary clips every clip counts as primary (nothing could be held out).
  const bool primary_only = n_primary >= 3;
  auto is_primary = [&](std::size_t i) { return !primary_only || weight(i) >= 1.0; };
  const std::size_t n_pool = primary_only ? n_primary : clips.size();
  const std::size_t n_val = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::lround(o.validation_fraction * n_pool)), 1, n_pool - 2);
  std::vector<Eigen::MatrixXd> train_seq, val_seq;
  std::vector<std::string> val_ids;
  MotionNetwork net;
  net.fear_class = fear_class;
  net.shape = o.shape;
  net.fps = o.fps;
  net.recurrent_dropout = o.recurrent_dropout;
  std::vector<double> train_weights;
  std::size_t primary_seen = 0;
  for (std::size_t r = 0; r < order.size(); ++r) {
    const MotionClip clip = resample_clip(clips[order[r]], o.fps);
    if (static_cast<int>(clip.frames.size()) < o.shape.window + 1)
      throw std::invalid_argument("train: clip '" + clip.id + "' is shorter than the window + 1 frame");
    Eigen::MatrixXd f = sequence_features(clip.frames);
    const bool primary = is_primary(order[r]);
    if (primary && primary_seen++ < n_val) {
      val_seq.push_back(std::move(f));
      val_ids.push_back(clip.id);
      continue;
    }
    train_seq.push_back(f);
    train_weights.push_back(weight(order[r]));
    if (!primary) continue;
    net.seed_windows.push_back(f.leftCols(o.shape.window).cast<float>());
    Eigen::Vector3d ls = Eigen::Vector3d::Zero(), rs = Eigen::Vector3d::Zero();
    for (const auto& fr : clip.frames) {
      ls += fr.l_shoulder;
      rs += fr.r_shoulder;
    }
    net.seed_l_shoulder.push_back(ls / double(clip.frames.size()));
    net.seed_r_shoulder.push_back(rs / double(clip.frames.size()));
  }
  // Normalisation from training frames only.
  Eigen::Index total = 0;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(kFeatureCount), sq = sum;
  for (const auto& s : train_seq) {
    sum += s.rowwise().sum();
    sq += s.cwiseAbs2().rowwise().sum();
    total += s.cols();
  }
  const Eigen::VectorXd mean = sum / double(total);
  const Eigen::VectorXd var = (sq / double(total) - mean.cwiseAbs2()).cwiseMax(1e-8);
  net.mean = mean.cast<float>();
  net.stdev = var.cwiseSqrt().cast<float>();

  std::vector<Eigen::MatrixXf> xs;
  std::vector<Eigen::VectorXf> ys;
  make_windows(net, train_seq, xs, ys);
  // Each window's clip weight (make_windows keeps sequence order, cols − window per sequence).
  std::vector<double> window_weight;
  for (std::size_t i = 0; i < train_seq.size(); ++i)
    window_weight.insert(window_weight.end(), std::max<Eigen::Index>(train_seq[i].cols() - o.shape.window, 0),
                         train_weights[i]);
  const bool weighted = std::any_of(window_weight.begin(), window_weight.end(), [](double w) { return w < 1.0; });
  std::size_t n_val_windows = 0;
  init_parameters(o.shape, net.theta, rng);

  const int T = o.shape.window, D = o.shape.input, H = o.shape.hidden;
  const auto P = static_cast<Eigen::Index>(net.theta.size());
  Adam adam(net.theta.size(), o.learning_rate);
  Eigen::VectorXf grad(P);
  std::vector<float> best = net.theta;
  double best_val = std::numeric_limits<double>::infinity();
  int best_epoch = 0, epoch = 0, stale = 0;
  double train_nll = 0;
  std::vector<std::size_t> all(xs.size()), idx;
  std::iota(all.begin(), all.end(), 0);
  std::normal_distribution<float> input_noise(0.0f, static_cast<float>(o.input_noise));
  std::uniform_real_distribution<double> coin(0.0, 1.0);
  for (epoch = 1; epoch <= o.max_epochs; ++epoch) {
    adam.set_learning_rate(o.learning_rate * std::pow(o.lr_decay, epoch - 1));
    // The order is shuffled in place epoch after epoch (as before weights existed, so unweighted
    // training reproduces earlier networks bit for bit); weighted windows are then thinned.
    std::shuffle(all.begin(), all.end(), rng);
    idx = all;
    if (weighted)
      idx.erase(std::remove_if(idx.begin(), idx.end(), [&](std::size_t i) { return coin(rng) >= window_weight[i]; }),
                idx.end());
    double epoch_loss = 0;
    for (std::size_t start = 0; start < idx.size(); start += static_cast<std::size_t>(o.batch)) {
      const int B = static_cast<int>(std::min<std::size_t>(o.batch, idx.size() - start));
      Mat<float> x(D, T * B), y(D, B);
      for (int b = 0; b < B; ++b) {
        const auto& w = xs[idx[start + b]];
        for (int t = 0; t < T; ++t) x.col(t * B + b) = w.col(t);
        y.col(b) = ys[idx[start + b]];
      }
      if (o.input_noise > 0)
        for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] += input_noise(rng);
      const Mat<float> mf = dropout_mask(H, B, o.recurrent_dropout, rng);
      const Mat<float> mb = dropout_mask(H, B, o.recurrent_dropout, rng);
      grad.setZero();
      const float loss = bilstm_mdn_loss<float>(o.shape, net.theta.data(), x, y, B, mf, mb, grad.data());
      epoch_loss += loss;
      grad /= static_cast<float>(B);
      const float norm = grad.norm();
      if (!std::isfinite(norm)) throw std::runtime_error("train: gradient became non-finite");
      if (norm > o.clip_norm) grad *= static_cast<float>(o.clip_norm / norm);
      adam.step(Eigen::Map<Eigen::VectorXf>(net.theta.data(), P), grad);
    }
    train_nll = epoch_loss / double(std::max<std::size_t>(idx.size(), 1));
    const double val = mean_window_nll(net, val_seq, &n_val_windows);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    if (on_epoch) on_epoch({epoch, train_nll, val, secs});
    if (val < best_val) {
      best_val = val;
      best = net.theta;
      best_epoch = epoch;
      stale = 0;
    } else if (++stale >= o.patience) {
      break;
    }
    if (o.max_seconds > 0 && secs > o.max_seconds) break;
  }
  net.theta = best;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  net.info = {{"seed", o.seed}, {"epochs", std::min(epoch, o.max_epochs)}, {"best_epoch", best_epoch},
              {"best_validation_nll", best_val}, {"final_train_nll", train_nll}, {"train_windows", xs.size()},
              {"validation_windows", n_val_windows}, {"validation_ids", val_ids},
              {"train_demonstrations", train_seq.size()}, {"batch", o.batch}, {"learning_rate", o.learning_rate},
              {"clip_norm", o.clip_norm}, {"input_noise", o.input_noise},
              {"recurrent_dropout", o.recurrent_dropout}, {"seconds", secs}};
  if (report) {
    report->epochs = std::min(epoch, o.max_epochs);
    report->best_epoch = best_epoch;
    report->best_validation_nll = best_val;
    report->final_train_nll = train_nll;
    report->seconds = secs;
    report->train_windows = xs.size();
    report->validation_windows = n_val_windows;
    report->validation_ids = val_ids;
  }
  return net;
}

}  // namespace startle::motion

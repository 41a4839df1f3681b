#include "models/motion/motion_network.hpp"

#include <cmath>

#include "models/common/tensor_archive.hpp"
#include "models/motion/arm_features.hpp"

namespace startle::motion {

using models::ModelFileError;

Eigen::MatrixXf MotionNetwork::normalise(const Eigen::MatrixXd& raw) const {
  Eigen::MatrixXf m = raw.cast<float>();
  m.colwise() -= mean;
  m.array().colwise() /= stdev.array();
  return m;
}

Eigen::MatrixXd MotionNetwork::denormalise(const Eigen::MatrixXf& norm) const {
  Eigen::MatrixXf m = norm;
  m.array().colwise() *= stdev.array();
  m.colwise() += mean;
  return m.cast<double>();
}

void save_motion_network(const MotionNetwork& net, const std::filesystem::path& file) {
  models::TensorArchive a;
  a.metadata = {{"format", "startle.motion_net"}, {"version", 1}, {"fear_class", net.fear_class},
                {"fps", net.fps}, {"window", net.shape.window}, {"hidden", net.shape.hidden},
                {"mixtures", net.shape.mixtures}, {"input", net.shape.input},
                {"recurrent_dropout", net.recurrent_dropout}, {"info", net.info}};
  const auto F = static_cast<std::int64_t>(kFeatureCount);
  a.put("theta", {static_cast<std::int64_t>(net.theta.size())}, net.theta);
  a.put("feature_mean", {F}, std::vector<float>(net.mean.data(), net.mean.data() + F));
  a.put("feature_std", {F}, std::vector<float>(net.stdev.data(), net.stdev.data() + F));
  const auto n = static_cast<std::int64_t>(net.seed_windows.size());
  std::vector<float> seeds, shoulders;
  for (std::size_t i = 0; i < net.seed_windows.size(); ++i) {
    const auto& w = net.seed_windows[i];
    seeds.insert(seeds.end(), w.data(), w.data() + w.size());  // column-major: frame by frame
    for (int k = 0; k < 3; ++k) shoulders.push_back(static_cast<float>(net.seed_l_shoulder[i](k)));
    for (int k = 0; k < 3; ++k) shoulders.push_back(static_cast<float>(net.seed_r_shoulder[i](k)));
  }
  a.put("seed_windows", {n, net.shape.window, F}, seeds);
  a.put("seed_shoulders", {n, 6}, shoulders);
  save_tensor_archive(a, file);
}

MotionNetwork load_motion_network(const std::filesystem::path& file) {
  const models::TensorArchive a = models::load_tensor_archive(file);
  const std::string f = file.string();
  const auto& m = a.metadata;
  if (!m.is_object() || m.value("format", "") != "startle.motion_net") throw ModelFileError(f, "not a startle motion network");
  MotionNetwork net;
  try {
    net.fear_class = m.at("fear_class").get<std::string>();
    net.fps = m.at("fps").get<double>();
    net.shape.window = m.at("window").get<int>();
    net.shape.hidden = m.at("hidden").get<int>();
    net.shape.mixtures = m.at("mixtures").get<int>();
    net.shape.input = m.at("input").get<int>();
    net.recurrent_dropout = m.value("recurrent_dropout", 0.0);
    net.info = m.value("info", nlohmann::json::object());
  } catch (const nlohmann::json::exception& e) {
    throw ModelFileError(f, std::string("bad metadata: ") + e.what());
  }
  if (net.shape.input != kFeatureCount) throw ModelFileError(f, "input size must be 13 (12 coordinates + progress)");
  try {
    net.shape.validate();
  } catch (const std::invalid_argument& e) {
    throw ModelFileError(f, e.what());
  }
  if (!(net.fps > 0 && net.fps <= 1000)) throw ModelFileError(f, "fps out of range");
  const auto F = static_cast<std::int64_t>(kFeatureCount);
  net.theta = a.get("theta", {static_cast<std::int64_t>(net.shape.param_count())}).values;
  for (float v : net.theta)
    if (!std::isfinite(v)) throw ModelFileError(f, "non-finite weight");
  net.mean = Eigen::Map<const Eigen::VectorXf>(a.get("feature_mean", {F}).values.data(), F);
  net.stdev = Eigen::Map<const Eigen::VectorXf>(a.get("feature_std", {F}).values.data(), F);
  if (!net.mean.allFinite() || !net.stdev.allFinite() || (net.stdev.array() <= 0).any())
    throw ModelFileError(f, "bad feature normalisation");
  auto it = a.tensors.find("seed_windows");
  if (it == a.tensors.end() || it->second.shape.size() != 3 || it->second.shape[0] < 1)
    throw ModelFileError(f, "missing seed_windows");
  const std::int64_t n = it->second.shape[0];
  const auto& seeds = a.get("seed_windows", {n, net.shape.window, F}).values;
  const auto& shoulders = a.get("seed_shoulders", {n, 6}).values;
  const std::size_t per = static_cast<std::size_t>(net.shape.window) * kFeatureCount;
  for (std::int64_t i = 0; i < n; ++i) {
    net.seed_windows.push_back(Eigen::Map<const Eigen::MatrixXf>(seeds.data() + i * per, F, net.shape.window));
    if (!net.seed_windows.back().allFinite()) throw ModelFileError(f, "non-finite seed window");
    net.seed_l_shoulder.emplace_back(shoulders[i * 6], shoulders[i * 6 + 1], shoulders[i * 6 + 2]);
    net.seed_r_shoulder.emplace_back(shoulders[i * 6 + 3], shoulders[i * 6 + 4], shoulders[i * 6 + 5]);
  }
  return net;
}

SlidingBiLstm::SlidingBiLstm(const MotionNetwork& net, int max_frames)
    : net_(net),
      proj_f_(4 * net.shape.hidden, max_frames),
      proj_b_(4 * net.shape.hidden, max_frames),
      z_(4 * net.shape.hidden),
      h_(net.shape.hidden),
      c_(net.shape.hidden),
      feat_(2 * net.shape.hidden),
      out_(net.shape.head_rows()) {}

void SlidingBiLstm::push_frame(const Eigen::VectorXf& x) {
  if (count_ >= proj_f_.cols()) throw std::logic_error("SlidingBiLstm: more frames than reserved");
  const auto f = lstm_view(net_.shape, net_.theta.data(), net_.shape.fwd());
  const auto b = lstm_view(net_.shape, net_.theta.data(), net_.shape.bwd());
  proj_f_.col(count_).noalias() = f.W * x;
  proj_f_.col(count_) += f.b;
  proj_b_.col(count_).noalias() = b.W * x;
  proj_b_.col(count_) += b.b;
  ++count_;
}

void SlidingBiLstm::run_direction(const Eigen::MatrixXf& proj, std::size_t offset, bool reverse) {
  const int H = net_.shape.hidden, T = net_.shape.window;
  const auto w = lstm_view(net_.shape, net_.theta.data(), offset);
  for (int step = 0; step < T; ++step) {
    const int frame = count_ - T + (reverse ? T - 1 - step : step);
    z_ = proj.col(frame);
    if (step > 0) z_.noalias() += w.U * h_;
    z_.head(2 * H) = (1.0f / (1.0f + (-z_.head(2 * H).array()).exp())).matrix();
    z_.segment(2 * H, H) = z_.segment(2 * H, H).array().tanh().matrix();
    z_.tail(H) = (1.0f / (1.0f + (-z_.tail(H).array()).exp())).matrix();
    if (step == 0) c_ = z_.head(H).cwiseProduct(z_.segment(2 * H, H));
    else c_ = z_.segment(H, H).cwiseProduct(c_) + z_.head(H).cwiseProduct(z_.segment(2 * H, H));
    h_ = z_.tail(H).cwiseProduct(c_.array().tanh().matrix());
  }
}

const Eigen::VectorXf& SlidingBiLstm::head_output() {
  const int H = net_.shape.hidden;
  if (count_ < net_.shape.window) throw std::logic_error("SlidingBiLstm: fewer frames than the window");
  run_direction(proj_f_, net_.shape.fwd(), false);
  feat_.head(H) = h_;
  run_direction(proj_b_, net_.shape.bwd(), true);
  feat_.tail(H) = h_;
  const Eigen::Map<const Eigen::MatrixXf> Wo(net_.theta.data() + net_.shape.head_w(), net_.shape.head_rows(), 2 * H);
  const Eigen::Map<const Eigen::VectorXf> bo(net_.theta.data() + net_.shape.head_b(), net_.shape.head_rows());
  out_.noalias() = Wo * feat_;
  out_ += bo;
  return out_;
}

Eigen::MatrixXf generate_normalised(const MotionNetwork& net, const Eigen::MatrixXf& seed_window,
                                    const SamplingParams& params, std::mt19937_64& rng) {
  const NetShape& n = net.shape;
  const int T = n.window, D = n.input, K = n.mixtures;
  if (seed_window.rows() != D || seed_window.cols() != T) throw std::invalid_argument("generate: bad seed window shape");
  if (!(params.temperature > 0)) throw std::invalid_argument("generate: temperature must be > 0");
  const MdnLayout L = n.mdn();
  const int max_frames = std::max(params.max_frames, T + 1);
  Eigen::MatrixXf seq(D, max_frames);
  seq.leftCols(T) = seed_window;
  const float progress_end = (1.0f - net.mean(kProgressRow)) / net.stdev(kProgressRow);
  const float inv_tau = static_cast<float>(1.0 / params.temperature);
  const float sigma_scale = static_cast<float>(std::sqrt(params.temperature));
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  SlidingBiLstm runner(net, max_frames);
  for (int t = 0; t < T; ++t) runner.push_frame(seq.col(t));
  Eigen::VectorXf w(K);
  int len = T;
  // A seed that already reached the end of its demonstration needs no generation.
  if (seq(kProgressRow, T - 1) >= progress_end) return seq.leftCols(T);
  while (len < max_frames) {
    const Eigen::VectorXf& out = runner.head_output();
    for (int k = 0; k < K; ++k) w(k) = out(k) * inv_tau;
    w = (w.array() - w.maxCoeff()).exp();
    float r = uni(rng) * w.sum();
    int k = 0;
    while (k < K - 1 && r >= w(k)) r -= w(k++);
    for (int d = 0; d < D; ++d) {
      const float s = std::clamp(out(L.log_sigma(k, d)), float(kMinLogSigma), float(kMaxLogSigma));
      seq(d, len) = seq(d, len - 1) + out(L.mu(k, d)) + std::exp(s) * sigma_scale * gauss(rng);
    }
    ++len;
    if (seq(kProgressRow, len - 1) >= progress_end || len == max_frames) break;
    runner.push_frame(seq.col(len - 1));
  }
  return seq.leftCols(len);
}

void make_windows(const MotionNetwork& net, const std::vector<Eigen::MatrixXd>& raw_sequences,
                  std::vector<Eigen::MatrixXf>& inputs, std::vector<Eigen::VectorXf>& targets) {
  const int T = net.shape.window;
  for (const auto& raw : raw_sequences) {
    const Eigen::MatrixXf norm = net.normalise(raw);
    for (Eigen::Index s = 0; s + T < norm.cols(); ++s) {
      inputs.push_back(norm.middleCols(s, T));
      targets.push_back(norm.col(s + T));
    }
  }
}

double mean_window_nll(const MotionNetwork& net, const std::vector<Eigen::MatrixXd>& raw_sequences, std::size_t* windows) {
  std::vector<Eigen::MatrixXf> xs;
  std::vector<Eigen::VectorXf> ys;
  make_windows(net, raw_sequences, xs, ys);
  if (windows) *windows = xs.size();
  if (xs.empty()) return std::nan("");
  const int T = net.shape.window, D = net.shape.input;
  const Mat<float> none;
  double total = 0;
  constexpr std::size_t kChunk = 256;
  for (std::size_t start = 0; start < xs.size(); start += kChunk) {
    const int B = static_cast<int>(std::min(kChunk, xs.size() - start));
    Mat<float> x(D, T * B), y(D, B);
    for (int b = 0; b < B; ++b) {
      for (int t = 0; t < T; ++t) x.col(t * B + b) = xs[start + b].col(t);
      y.col(b) = ys[start + b];
    }
    total += bilstm_mdn_loss<float>(net.shape, net.theta.data(), x, y, B, none, none, nullptr);
  }
  return total / double(xs.size());
}

}  // namespace startle::motion

// One trained fear-class network with everything needed to run it: the BiLSTM-MDN weights,
// the feature normalisation, the seed windows (first frames of the training demonstrations)
// and their shoulder positions; saved as a tensor archive (models/common/tensor_archive.hpp).
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "models/motion/bilstm_mdn.hpp"

namespace startle::motion {

struct MotionNetwork {
  std::string fear_class;
  NetShape shape;
  double fps = 15.0;               // frame rate the network was trained at
  double recurrent_dropout = 0.4;  // training-time only; recorded for provenance
  std::vector<float> theta;        // shape.param_count() values
  Eigen::VectorXf mean, stdev;     // feature normalisation (kFeatureCount each)
  std::vector<Eigen::MatrixXf> seed_windows;  // raw features, kFeatureCount × window each
  std::vector<Eigen::Vector3d> seed_l_shoulder, seed_r_shoulder;
  nlohmann::json info = nlohmann::json::object();  // training provenance (split, epochs, scores)

  Eigen::MatrixXf normalise(const Eigen::MatrixXd& raw) const;
  Eigen::MatrixXd denormalise(const Eigen::MatrixXf& norm) const;
};

void save_motion_network(const MotionNetwork& net, const std::filesystem::path& file);
// Throws models::ModelFileError for a missing, corrupt or inconsistent file.
MotionNetwork load_motion_network(const std::filesystem::path& file);

// Sampling temperature τ (one convention, documented in MODEL.md): mixing weights become
// softmax(logit / τ) and every standard deviation is multiplied by √τ (variance × τ, as the
// sketch-rnn paper states; its code instead scales σ by τ²).
struct SamplingParams {
  double temperature = 1.0;
  int max_frames = 150;
};

// Autoregressive generation from a normalised seed window (kFeatureCount × window): returns
// the whole normalised sequence (seed frames first) up to the first frame whose progress ≥ 1
// (inclusive) or max_frames.
Eigen::MatrixXf generate_normalised(const MotionNetwork& net, const Eigen::MatrixXf& seed_window,
                                    const SamplingParams& params, std::mt19937_64& rng);

// Inference for one window at a time without allocations: each frame's input projections
// W·x + b (both directions) are computed once when the frame is added, then reused by all the
// windows that contain it. Gives the same head output as bilstm_mdn_forward.
class SlidingBiLstm {
 public:
  SlidingBiLstm(const MotionNetwork& net, int max_frames);
  void push_frame(const Eigen::VectorXf& normalised_frame);
  int frames() const { return count_; }
  // Head output (mdn().rows()) for the window of the last `window` frames.
  const Eigen::VectorXf& head_output();

 private:
  const MotionNetwork& net_;
  Eigen::MatrixXf proj_f_, proj_b_;  // 4H × max_frames
  Eigen::VectorXf z_, h_, c_, feat_, out_;
  int count_ = 0;
  void run_direction(const Eigen::MatrixXf& proj, std::size_t offset, bool reverse);
};

// Mean NLL per predicted frame (normalised-feature space, nats) over all windows of the
// given raw feature sequences; also the number of windows.
double mean_window_nll(const MotionNetwork& net, const std::vector<Eigen::MatrixXd>& raw_sequences,
                       std::size_t* windows = nullptr);

// Builds the windows (normalised) of raw sequences: x = kFeatureCount × window·B step-major,
// y = kFeatureCount × B. sequences shorter than window + 1 contribute nothing.
void make_windows(const MotionNetwork& net, const std::vector<Eigen::MatrixXd>& raw_sequences,
                  std::vector<Eigen::MatrixXf>& inputs, std::vector<Eigen::VectorXf>& targets);

}  // namespace startle::motion

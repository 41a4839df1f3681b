// The product's collaborators of FearModule: the real models (models/) behind core's ports —
// the SoundWatcher as Hearing, the shipped sound classifier, detector and motion networks, the
// NAO arm retargeter and the head-turn planner. Only the composition root (product_pipeline.cpp)
// includes this; core never sees models/.
#pragma once
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/audio/audio_error.hpp"
#include "core/audio/audio_io.hpp"
#include "core/audio/audio_settings.hpp"
#include "core/audio/mic_array.hpp"
#include "core/audio/mic_array_simulator.hpp"
#include "core/audio/sound_watcher.hpp"
#include "core/config/config_loader.hpp"
#include "core/kinematics/arm_retargeter.hpp"
#include "core/kinematics/head_turn.hpp"
#include "core/kinematics/kinematics_config.hpp"
#include "core/kinematics/nao_model.hpp"
#include "core/pipeline/fear_module.hpp"
#include "core/pipeline/scenario.hpp"
#include "core/robot/naoqi_robot.hpp"
#include "core/robot/sim_robot.hpp"
#include "models/detector/detector.hpp"
#include "models/detector/detector_spec.hpp"
#include "models/motion/motion_generator.hpp"
#include "models/sound/sound_classifier.hpp"

namespace startle::pipeline {

namespace product {

class WatcherHearing : public Hearing {
 public:
  WatcherHearing(const audio::WatcherConfig& c, const audio::MicArray& m) : watcher_(c, m) {}
  std::vector<HearingEvent> push(double t, const audio::AudioClip& block) override {
    std::vector<HearingEvent> out;
    for (auto& ev : watcher_.push(t, block)) {
      HearingEvent h;
      if (auto* ls = std::get_if<audio::LoudSound>(&ev)) {
        h.kind = HearingEvent::Kind::LoudSound;
        h.onset = {ls->t0_s, ls->azimuth_deg, ls->elevation_deg, ls->confidence, ls->level_dbfs};
      } else if (auto* rd = std::get_if<audio::RefinedDirection>(&ev)) {
        h.kind = HearingEvent::Kind::Direction;
        h.onset = {rd->t0_s, rd->azimuth_deg, rd->elevation_deg, rd->confidence, 0.0};
      } else {
        auto& cc = std::get<audio::CapturedClip>(ev);
        h.kind = HearingEvent::Kind::Clip;
        h.onset.t0_s = cc.t0_s;
        h.onset.azimuth_deg = cc.azimuth_deg;
        h.onset.elevation_deg = cc.elevation_deg;
        h.onset.confidence = cc.confidence;
        h.clip_start_s = cc.clip_start_s;
        h.clip = std::move(cc.clip);
        h.early = cc.early;
      }
      out.push_back(std::move(h));
    }
    return out;
  }
  void set_sensitivity(double s) override { watcher_.set_sensitivity(s); }

 private:
  audio::SoundWatcher watcher_;
};

class Classifier : public SoundClassifierPort {
 public:
  explicit Classifier(std::unique_ptr<sound::SoundClassifier> c) : c_(std::move(c)) {}
  const std::vector<std::string>& class_names() const override { return c_->class_names(); }
  std::vector<float> classify(const audio::AudioClip& clip) const override { return c_->classify(clip); }

 private:
  std::unique_ptr<sound::SoundClassifier> c_;
};

class ObjectDetector : public ObjectDetectorPort {
 public:
  explicit ObjectDetector(std::unique_ptr<detector::Detector> d) : d_(std::move(d)) {}
  std::vector<DetectedObject> detect(const cv::Mat& bgr) const override {
    std::vector<DetectedObject> out;
    for (const auto& d : d_->detect(bgr)) out.push_back({d.label, d.object, d.confidence, d.box});
    return out;
  }

 private:
  std::unique_ptr<detector::Detector> d_;
};

class Motion : public MotionPort {
 public:
  Motion(motion::MotionGenerator g, motion::SampleOptions options) : g_(std::move(g)), options_(options) {}
  std::vector<std::string> fear_classes() const override { return g_.fear_classes(); }
  HumanMotion sample(const std::string& fear_class, std::uint64_t seed) const override {
    const auto s = g_.sample(fear_class, seed, options_);
    HumanMotion m;
    m.fear_class = s.fear_class;
    m.seed = s.seed;
    m.fps = s.fps;
    for (const auto& f : s.frames) {
      HumanArmPoints p{};
      const Eigen::Vector3d* pts[6] = {&f.l_shoulder, &f.l_elbow, &f.l_wrist, &f.r_shoulder, &f.r_elbow, &f.r_wrist};
      for (int i = 0; i < 6; ++i)
        for (int k = 0; k < 3; ++k) p[static_cast<std::size_t>(3 * i + k)] = (*pts[i])[k];
      m.frames.push_back(p);
    }
    return m;
  }

 private:
  motion::MotionGenerator g_;
  motion::SampleOptions options_;
};

class Retarget : public RetargetPort {
 public:
  Retarget(kinematics::NaoModel model, kinematics::RetargetParams params, double control_period_s, double lead_in_s)
      : model_(std::move(model)), r_(model_, params), period_(control_period_s), lead_in_(lead_in_s) {}
  robot::JointTrajectory retarget(const HumanMotion& m) const override {
    std::vector<kinematics::HumanArmFrame> frames;
    for (const auto& p : m.frames) {
      auto v = [&](int i) { return Eigen::Vector3d(p[3 * i], p[3 * i + 1], p[3 * i + 2]); };
      frames.push_back({v(0), v(1), v(2), v(3), v(4), v(5)});
    }
    const auto tt = r_.retarget(frames, m.fps, period_);
    robot::JointTrajectory t;
    t.joint_names = tt.joint_names;
    t.angles = tt.angles;
    for (double s : tt.times_s) t.times_s.push_back(s - tt.times_s.front() + lead_in_);
    return t;
  }

 private:
  kinematics::NaoModel model_;
  kinematics::ArmRetargeter r_;
  double period_, lead_in_;
};

class HeadTurn : public TurnPlannerPort {
 public:
  HeadTurn(kinematics::NaoModel model, kinematics::HeadTurnParams params) : model_(std::move(model)), params_(params) {}
  TurnPlan plan(double azimuth_deg) const override {
    const auto h = kinematics::plan_head_turn(model_, azimuth_deg, params_);
    TurnPlan p;
    p.target = {h.head_yaw_rad, h.head_pitch_rad, h.body_turn_rad};
    for (std::size_t i = 0; i < 3; ++i) {
      p.view_azimuths_deg[i] = h.capture_azimuths_deg[i];
      p.views[i] = {h.capture_head_yaws_rad[i], h.capture_head_pitches_rad[i], h.body_turn_rad};
    }
    return p;
  }

 private:
  kinematics::NaoModel model_;
  kinematics::HeadTurnParams params_;
};

}  // namespace product



}  // namespace startle::pipeline

// The collaborators FearModule drives, as small interfaces: hearing (onset + clip), sound
// classifier, object detector, motion generator, retargeter and head-turn planner. The product
// wires the real models (server/product/product_adapters.hpp); tests pass small real implementations.
#pragma once
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/audio/audio_clip.hpp"
#include "core/robot/robot.hpp"
#include "core/vision/detection.hpp"

namespace startle::pipeline {

// A sudden loud sound: when (robot clock), from where (head frame, deg, + = left) and how sure.
struct LoudSound {
  double t0_s = 0;
  double azimuth_deg = 0, elevation_deg = 0;
  double confidence = 0;
  double level_dbfs = 0;
};

struct HearingEvent {
  // LoudSound: an onset, localised on its first milliseconds. Direction: the same sound localised
  // again on a longer window (onset.t0_s names the sound; onset's direction is the new one), sent
  // while the robot is still turning. Clip: its audio, for the classifier.
  enum class Kind { LoudSound, Direction, Clip } kind = Kind::LoudSound;
  LoudSound onset;           // for every kind: the onset the event belongs to
  double clip_start_s = 0;   // Clip: robot time of the clip's first frame (from the pre-roll)
  audio::AudioClip clip;     // Clip: the 4-channel capture around the onset
  // Clip: an early, shorter capture (the first second after the onset), so the trial can decide
  // before the full clip has arrived; the full clip follows.
  bool early = false;
};

// Consumes the robot's audio blocks in order; returns what it found in this block.
class Hearing {
 public:
  virtual ~Hearing() = default;
  virtual std::vector<HearingEvent> push(double block_start_s, const audio::AudioClip& block) = 0;
  virtual void set_sensitivity(double sensitivity_0_1) = 0;
};

class SoundClassifierPort {
 public:
  virtual ~SoundClassifierPort() = default;
  virtual const std::vector<std::string>& class_names() const = 0;
  // Probabilities over class_names(); any rate/channel count.
  virtual std::vector<float> classify(const audio::AudioClip& clip) const = 0;
};

// label (the detector's class), object (mapped scene object, "" if unmapped), confidence, box.
using DetectedObject = vision::Detection;

class ObjectDetectorPort {
 public:
  virtual ~ObjectDetectorPort() = default;
  virtual std::vector<DetectedObject> detect(const cv::Mat& bgr) const = 0;
};

// One frame of human arm landmarks in MediaPipe world convention (metres, x right, y down,
// z away from the camera): l_shoulder, l_elbow, l_wrist, r_shoulder, r_elbow, r_wrist, each xyz
// (the layout of kinematics::HumanArmFrame).
using HumanArmPoints = std::array<double, 18>;

struct HumanMotion {
  std::string fear_class;
  std::uint64_t seed = 0;
  double fps = 30;
  std::vector<HumanArmPoints> frames;
};

class MotionPort {
 public:
  virtual ~MotionPort() = default;
  virtual std::vector<std::string> fear_classes() const = 0;
  virtual HumanMotion sample(const std::string& fear_class, std::uint64_t seed) const = 0;
};

class RetargetPort {
 public:
  virtual ~RetargetPort() = default;
  // Arm joint trajectory (times from the start of play()) for the human motion.
  virtual robot::JointTrajectory retarget(const HumanMotion& motion) const = 0;
};

struct TurnPlan {
  robot::TurnTarget target;                  // look at the sound
  std::array<double, 3> view_azimuths_deg{}; // θ, θ-15°, θ+15° (trial frame)
  std::array<robot::TurnTarget, 3> views{};  // poses for those views
};

class TurnPlannerPort {
 public:
  virtual ~TurnPlannerPort() = default;
  // `azimuth_deg` in the trial frame (body heading at trial start = 0, + = left).
  virtual TurnPlan plan(double azimuth_deg) const = 0;
};

}  // namespace startle::pipeline
